//! Wire types shared by the `cranetwin` binary, its tests and its clients.
//! Every quantity is SI, angles in radians; field names carry a unit where
//! it is not obvious from the coordinate list.

pub mod bus;
pub mod feed;
pub mod model;
pub mod rest;
