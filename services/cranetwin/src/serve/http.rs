//! The HTTP listener: the router served on hyper's HTTP/1 connections,
//! with three guards that `axum::serve` does not offer.
//!
//! - A client must send a request's headers within the header-read
//!   timeout of opening the connection or of the previous response (a
//!   client that trickles a byte at a time, or holds an idle connection,
//!   is closed).
//! - At most `max_connections` connections are served at once (more wait
//!   in the kernel's backlog), so that open sockets cannot take the
//!   process's file descriptors.
//! - One client holds at most `max_connections_per_client` of them: its
//!   next connection is answered `429` (problem+json, with `Retry-After`)
//!   and closed, so that one client opening SSE streams without end cannot
//!   leave every other waiting in the backlog. A client is an IPv4
//!   address or an IPv6 /64 ([`client_of`]): a host is usually given a
//!   whole /64, and could otherwise take another share with each address.
//!
//! SSE streams are unaffected otherwise: once a request is read, the
//! response may last as long as it likes. All three are in the
//! configuration file (`header_read_timeout_s`, `max_connections`,
//! `max_connections_per_client`).

use std::collections::HashMap;
use std::convert::Infallible;
use std::net::{IpAddr, Ipv6Addr};
use std::pin::pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Body;
use axum::extract::Request;
use axum::response::IntoResponse;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::net::TcpListener;
use tokio::sync::{watch, Semaphore};
use tower_service::Service;

use super::error::ApiError;

/// How connections are served.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub header_read_timeout: Duration,
    pub max_connections: usize,
    pub max_connections_per_client: usize,
}

/// Connections being answered `429` at once; past them a refused
/// connection is closed unanswered.
const REFUSALS_IN_FLIGHT: usize = 16;

/// How long a refused connection may take to send its request.
const REFUSAL_READ_TIMEOUT: Duration = Duration::from_secs(1);

/// What the listener counts, for `/metrics`.
#[derive(Debug, Default)]
pub struct ListenerStats {
    /// Connections answered `429` for their client's share.
    pub refused_per_client: AtomicU64,
}

/// The client a peer address belongs to, for its share of connections: an
/// IPv4 address itself (also when it comes IPv4-mapped, `::ffff:a.b.c.d`),
/// an IPv6 address its /64 (the address with its last 64 bits zero).
fn client_of(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(_) => ip,
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => IpAddr::V6(Ipv6Addr::from_bits(v6.to_bits() & !u128::from(u64::MAX))),
        },
    }
}

/// Open connections by client ([`client_of`]). Taken at a connection's
/// open and close only, never per request.
#[derive(Debug, Default)]
struct Clients(Mutex<HashMap<IpAddr, usize>>);

/// One open connection of a client; its count drops with it.
struct ClientSlot {
    clients: Arc<Clients>,
    ip: IpAddr,
}

impl Clients {
    /// A slot for `ip`, or `None` if it holds `max` already.
    fn enter(self: &Arc<Self>, ip: IpAddr, max: usize) -> Option<ClientSlot> {
        let mut open = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let n = open.entry(ip).or_insert(0);
        if *n >= max {
            return None;
        }
        *n += 1;
        Some(ClientSlot {
            clients: self.clone(),
            ip,
        })
    }
}

impl Drop for ClientSlot {
    fn drop(&mut self) {
        let mut open = self.clients.0.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(n) = open.get_mut(&self.ip) {
            *n -= 1;
            if *n == 0 {
                open.remove(&self.ip);
            }
        }
    }
}

/// Serves `app` on `listener` until `stop` turns true, then asks every
/// connection to close after its request in flight and returns once all
/// have (the caller bounds that wait).
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    stats: Arc<ListenerStats>,
    mut stop: watch::Receiver<bool>,
) {
    let slots = Arc::new(Semaphore::new(limits.max_connections));
    let clients = Arc::new(Clients::default());
    let refusals = Arc::new(Semaphore::new(REFUSALS_IN_FLIGHT));
    let mut connections = tokio::task::JoinSet::new();
    loop {
        let slot = tokio::select! {
            s = slots.clone().acquire_owned() => match s {
                Ok(s) => s,
                Err(_) => break,
            },
            _ = stopped(&mut stop) => break,
        };
        let (stream, peer) = tokio::select! {
            r = listener.accept() => match r {
                Ok(accepted) => accepted,
                Err(e) => {
                    // Out of descriptors, or a connection reset before it
                    // was taken: not the listener's end.
                    eprintln!("cranetwin: accepting a connection: {e}");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            _ = stopped(&mut stop) => break,
        };
        let _ = stream.set_nodelay(true);
        let io = TokioIo::new(stream);
        match clients.enter(client_of(peer.ip()), limits.max_connections_per_client) {
            Some(client) => {
                let app = app.clone();
                let service = hyper::service::service_fn(move |req: Request<Incoming>| {
                    let mut app = app.clone();
                    async move {
                        Ok::<_, Infallible>(
                            app.call(req.map(Body::new))
                                .await
                                .unwrap_or_else(|e| match e {}),
                        )
                    }
                });
                let timeout = limits.header_read_timeout;
                let held = (slot, client);
                connections.spawn(drive(io, service, timeout, true, held, stop.clone()));
            }
            None => {
                // A refused connection gives its slot back at once and
                // waits at most `REFUSAL_READ_TIMEOUT` for its request, so
                // that the client reads the 429 rather than a reset.
                // Refusals in flight are few; past them a refused
                // connection is closed unanswered. Either way a client
                // opening connections without end takes no slot from the
                // others.
                stats.refused_per_client.fetch_add(1, Ordering::Relaxed);
                drop(slot);
                let Ok(refusal) = refusals.clone().try_acquire_owned() else {
                    continue;
                };
                let max = limits.max_connections_per_client;
                let service = hyper::service::service_fn(move |_: Request<Incoming>| async move {
                    Ok::<_, Infallible>(
                        ApiError::TooManyConnections(format!(
                            "this client (its address, or its IPv6 /64) holds {max} open \
                             connections, the service's max_connections_per_client: close one, \
                             or reuse it"
                        ))
                        .into_response(),
                    )
                });
                let timeout = limits.header_read_timeout.min(REFUSAL_READ_TIMEOUT);
                connections.spawn(drive(io, service, timeout, false, refusal, stop.clone()));
            }
        }
        while connections.try_join_next().is_some() {}
    }
    drop(listener);
    while connections.join_next().await.is_some() {}
}

/// Serves one connection with `service` until it closes, or until `stop`
/// turns true, then lets its request in flight finish. `held` (its
/// connection slot, its client's share, or its refusal's) is released
/// when the connection is gone.
async fn drive<S, H>(
    io: TokioIo<tokio::net::TcpStream>,
    service: S,
    header_read_timeout: Duration,
    keep_alive: bool,
    held: H,
    mut stop: watch::Receiver<bool>,
) where
    S: hyper::service::Service<
        Request<Incoming>,
        Response = axum::response::Response,
        Error = Infallible,
    >,
    S::Future: Send + 'static,
    H: Send,
{
    let _held = held;
    let conn = hyper::server::conn::http1::Builder::new()
        .timer(TokioTimer::new())
        .header_read_timeout(header_read_timeout)
        .keep_alive(keep_alive)
        .serve_connection(io, service);
    let mut conn = pin!(conn);
    tokio::select! {
        _ = conn.as_mut() => {}
        _ = stopped(&mut stop) => {
            conn.as_mut().graceful_shutdown();
            let _ = conn.await;
        }
    }
}

/// Resolves once `stop` is true (or its sender is gone).
async fn stopped(stop: &mut watch::Receiver<bool>) {
    let _ = stop.wait_for(|s| *s).await;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_client_is_an_ipv4_address_or_an_ipv6_slash_64() {
        let ip = |s: &str| s.parse::<IpAddr>().unwrap();
        assert_eq!(client_of(ip("192.0.2.7")), ip("192.0.2.7"));
        assert_eq!(client_of(ip("::ffff:192.0.2.7")), ip("192.0.2.7"));
        assert_eq!(
            client_of(ip("2001:db8:1:2:aaaa:bbbb:cccc:dddd")),
            ip("2001:db8:1:2::")
        );
        assert_eq!(
            client_of(ip("2001:db8:1:2::1")),
            client_of(ip("2001:db8:1:2:ffff::9"))
        );
        assert_ne!(
            client_of(ip("2001:db8:1:2::1")),
            client_of(ip("2001:db8:1:3::1"))
        );
        assert_eq!(client_of(ip("::1")), ip("::"));
    }
}
