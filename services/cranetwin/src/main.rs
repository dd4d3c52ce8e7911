//! `cranetwin`: digital twins of cranes on moving vessels.
//!
//! The binary runs the twin service (`serve`, with `openapi` printing its
//! OpenAPI document), inspects plants (`model eval`, `model linearize`,
//! `model describe`), runs scenario files (`simulate`), reproduces the
//! thesis's results (`reproduce`) and benchmarks the dynamics engine
//! (`bench engine`).

mod bench;
mod bench_service;
mod cli;
mod feed_cmd;
mod model_cmd;
mod reproduce;
mod sea_cmd;
mod serve;
mod simulate;

use clap::Parser;

fn main() -> std::process::ExitCode {
    if let Err(e) = cranetwin_dynamics::cpu::check() {
        eprintln!("cranetwin: {e}");
        return std::process::ExitCode::from(2);
    }
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cranetwin: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
