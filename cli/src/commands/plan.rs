//! `accelcal plan`: list the presets, print one as TOML to edit, or check a plan file.

use crate::failure::CliResult;
use crate::input::load_plan;
use crate::output::print;
use accelcal::formats::plan_toml::write_plan_toml;
use accelcal::plan::{PRESET_NAMES, Rig, preset};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: PlanCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum PlanCommand {
    /// List the preset plans.
    List,
    /// Print a plan (a preset name or a TOML file) as TOML, ready to edit.
    Show {
        /// A preset name (centrifuge12, tumble6) or a plan TOML file.
        #[arg(value_name = "NAME|FILE")]
        plan: String,
        /// Local gravity in m/s²; overrides the plan's.
        #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
        gravity: Option<f64>,
    },
}

pub fn run(args: &Args) -> CliResult {
    match &args.command {
        PlanCommand::List => {
            let mut text = String::new();
            for name in PRESET_NAMES {
                if let Some(plan) = preset(name) {
                    let rig = match &plan.rig {
                        Rig::Centrifuge(_) => "centrifuge",
                        Rig::GravityField { .. } => "gravity field",
                    };
                    text.push_str(&format!(
                        "{name:<14} {rig}, {} positions, {} steps: {}\n",
                        plan.positions.len(),
                        plan.step_count(),
                        plan.description
                    ));
                }
            }
            print(&text)
        }
        PlanCommand::Show { plan, gravity } => {
            let plan = load_plan(plan, *gravity)?;
            print(&write_plan_toml(&plan))
        }
    }
}
