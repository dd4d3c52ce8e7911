//! `cranetwin`: digital twins of cranes on moving vessels.
//!
//! Today the binary inspects plants (`model eval`, `model linearize`,
//! `model describe`), runs scenario files (`simulate`), reproduces the
//! thesis's results (`reproduce`) and benchmarks the dynamics engine
//! (`bench engine`).

mod bench;
mod cli;
mod model_cmd;
mod reproduce;
mod simulate;
// The twin service's store; `serve` (the scheduler and REST layers) is its
// user and lands next. Until then only its tests call it (and its
// re-exported API is unused), hence the allow; remove it with `serve`.
#[allow(dead_code, unused_imports)]
mod store;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cranetwin: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
