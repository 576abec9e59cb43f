//! Prints the MODEL.md §10 metrics of the seed's experiments (§9) for the boundary-layer SMC,
//! the seed's pure-sign SMC and the robust PID at true masses 1.5, 2.5 and 3.5 kg.
//!
//! Usage: `experiments [--plant rigid|paper|elastic]`

use cablegym_core::experiment::{run, Experiment, ExperimentConfig};
use cablegym_core::metrics::Metrics;
use cablegym_core::plant::PlantKind;
use std::process::ExitCode;

const CONTROLLERS: [&str; 4] = ["smc", "smc_sign", "pid", "smc_integral"];
const MASSES: [f64; 3] = [1.5, 2.5, 3.5];

fn parse_plant() -> Result<PlantKind, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [] => Ok(PlantKind::Rigid),
        [flag, name] if flag == "--plant" => PlantKind::parse(name).map_err(|e| e.to_string()),
        _ => Err("usage: experiments [--plant rigid|paper|elastic]".to_string()),
    }
}

fn main() -> ExitCode {
    let plant = match parse_plant() {
        Ok(p) => p,
        Err(msg) => {
            eprintln!("{msg}");
            return ExitCode::from(2);
        }
    };
    println!(
        "| task | controller | mass_kg | {} |",
        Metrics::NAMES.join(" | ")
    );
    println!("|{}", "---|".repeat(3 + Metrics::NAMES.len()));
    for experiment in Experiment::ALL {
        for controller in CONTROLLERS {
            for mass in MASSES {
                let mut cfg = ExperimentConfig::new(experiment);
                cfg.controller = controller.to_string();
                cfg.mass = mass;
                cfg.plant = plant;
                let result = match run(&cfg) {
                    Ok(r) => r,
                    Err(e) => {
                        eprintln!("{e}");
                        return ExitCode::FAILURE;
                    }
                };
                let cells: Vec<String> = result
                    .metrics
                    .values()
                    .iter()
                    .map(|v| format_metric(*v))
                    .collect();
                println!(
                    "| {} | {controller} | {mass:.1} | {} |",
                    experiment.name(),
                    cells.join(" | ")
                );
            }
        }
    }
    println!();
    println!(
        "Tracking metrics cover t >= 1 s; the others the whole run (steps 5 s, circle 10 s). \
         Control 1 kHz, RK4 at 2 kHz, {} plant; controllers assume 2.5 kg and rigid cables.",
        PlantKind::NAMES[plant as usize]
    );
    ExitCode::SUCCESS
}

fn format_metric(v: f64) -> String {
    if v.abs() >= 100.0 || v == 0.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}
