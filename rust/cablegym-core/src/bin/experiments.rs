//! Prints the MODEL.md §10 metrics of the seed's experiments (§9) for the boundary-layer SMC,
//! the seed's pure-sign SMC, the robust PID and the integral SMC at true masses 1.5, 2.5 and
//! 3.5 kg.
//!
//! Usage: `experiments [--plant rigid|paper|elastic] [--integral-gain KI]` (KI: the integral
//! SMC's Λ_I, 1/s², default 40).

use cablegym_core::controller::{check_integral_gain, IntegralGains};
use cablegym_core::experiment::{run, Experiment, ExperimentConfig};
use cablegym_core::metrics::Metrics;
use cablegym_core::plant::PlantKind;
use cablegym_core::Vec3;
use std::process::ExitCode;

const CONTROLLERS: [&str; 4] = ["smc", "smc_sign", "pid", "smc_integral"];
const MASSES: [f64; 3] = [1.5, 2.5, 3.5];
const USAGE: &str = "usage: experiments [--plant rigid|paper|elastic] [--integral-gain KI]";

/// The plant and the integral gain the command line asks for.
fn parse_args() -> Result<(PlantKind, Option<Vec3>), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut plant, mut gain) = (PlantKind::Rigid, None);
    for pair in args.chunks(2) {
        match pair {
            [flag, name] if flag == "--plant" => {
                plant = PlantKind::parse(name).map_err(|e| e.to_string())?
            }
            [flag, value] if flag == "--integral-gain" => {
                let ki: f64 = value
                    .parse()
                    .map_err(|_| format!("--integral-gain must be a number, got {value:?}"))?;
                check_integral_gain(&Vec3::repeat(ki)).map_err(|e| e.to_string())?;
                gain = Some(Vec3::repeat(ki));
            }
            _ => return Err(USAGE.to_string()),
        }
    }
    Ok((plant, gain))
}

fn main() -> ExitCode {
    let (plant, integral_gain) = match parse_args() {
        Ok(parsed) => parsed,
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
                if let Some(ki) = integral_gain {
                    cfg.integral_gain = ki;
                }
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
         Control 1 kHz, RK4 at 2 kHz, {} plant; controllers assume 2.5 kg and rigid cables; \
         smc_integral's integral gain {} 1/s².",
        PlantKind::NAMES[plant as usize],
        integral_gain.unwrap_or(IntegralGains::default().ki).x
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
