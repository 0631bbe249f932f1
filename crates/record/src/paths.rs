//! The timeline and every entity path a recording uses, each defined once here.

use crate::visuals::CARRIERS;

/// Name of the timeline every temporal row is logged on (seconds of simulated time).
pub const SIM_TIME: &str = "sim_time";

/// The model's description (a markdown document).
pub(crate) const MODEL: &str = "model";
/// The 3D scene in {G} (north-east-down).
pub(crate) const WORLD: &str = "world";
/// The ground link (only its URDF visuals are logged under it).
pub(crate) const BASE: &str = "world/base";
/// The kingpost link, frame {0}.
pub(crate) const KINGPOST: &str = "world/kingpost";
/// The arm link, frame {1}.
pub(crate) const ARM: &str = "world/arm";
/// The forearm link, frame {2}.
pub(crate) const FOREARM: &str = "world/forearm";
/// The two cables as line strips, coloured by tension.
pub(crate) const CABLES: &str = "world/cables";
/// The pulleys that carry a cable.
pub(crate) const PULLEYS: &str = "world/pulleys";
/// The named points of the crane.
pub(crate) const POINTS: &str = "world/points";
/// The payload at K.
pub(crate) const PAYLOAD: &str = "world/payload";
/// The desired position K_d of the payload.
pub(crate) const TARGET: &str = "world/target";
/// The payload's recent trail.
pub(crate) const TRAIL: &str = "world/trail";
/// A mission's payload on the hook (at its lifting point).
pub(crate) const HOOKED: &str = "world/hooked";
/// The sling from K to the hooked payload.
pub(crate) const SLING: &str = "world/sling";
/// The payloads a mission has set down, where they were released.
pub(crate) const PLACED: &str = "world/placed";
/// The pads payloads rest on (a mission's terrain).
pub(crate) const PADS: &str = "world/pads";
/// The force and moment at the kingpost's base, the shoulder and the elbow (what each joint's
/// parent exerts on its child), as arrows from the joints' origins (0.01 m per N or N m).
pub(crate) const LOADS: &str = "world/loads";
/// The loads on the structure: the base's force and moment, the shoulder's and elbow's bending
/// moments, the hook load (N, N m).
pub(crate) const PLOT_LOADS: &str = "plots/loads";
/// Joint angles θ and θ_d (deg).
pub(crate) const PLOT_ANGLES: &str = "plots/angles";
/// Joint errors e (deg).
pub(crate) const PLOT_ERRORS: &str = "plots/errors";
/// Motor commands ω_c and speeds ω (rad/s).
pub(crate) const PLOT_MOTORS: &str = "plots/motors";
/// Cable tensions (N).
pub(crate) const PLOT_TENSIONS: &str = "plots/tensions";
/// Spreader configurations as numbers (step signals).
pub(crate) const PLOT_CONFIGS: &str = "plots/configs";
/// The estimate's error θ̂ − θ beside the encoders' θ_sensed − θ and θ̂'s ±2σ band, per joint
/// (deg).
pub(crate) const PLOT_ESTIMATE: &str = "plots/estimate";
/// The parent of the configuration bars.
pub(crate) const BARS: &str = "bars";
/// The configuration of cable A that the controller believes.
pub(crate) const BAR_BELIEVED_A: &str = "bars/believed/cable_a";
/// The configuration of cable B that the controller believes.
pub(crate) const BAR_BELIEVED_B: &str = "bars/believed/cable_b";
/// The configuration of cable A the state estimator believes (with `--estimator`).
pub(crate) const BAR_FILTER_A: &str = "bars/filter/cable_a";
/// The configuration of cable B the state estimator believes (with `--estimator`).
pub(crate) const BAR_FILTER_B: &str = "bars/filter/cable_b";
/// The configuration of cable A in the plant (from its pulley contacts).
pub(crate) const BAR_PLANT_A: &str = "bars/plant/cable_a";
/// The configuration of cable B in the plant (from its pulley contacts).
pub(crate) const BAR_PLANT_B: &str = "bars/plant/cable_b";
/// The text event log.
pub(crate) const EVENTS: &str = "events";

/// The entity path of each link of [`CARRIERS`], in the same order.
pub(crate) const LINKS: [&str; CARRIERS.len()] = [BASE, KINGPOST, ARM, FOREARM];
/// The believed configuration bars of cables A and B.
pub(crate) const BARS_BELIEVED: [&str; 2] = [BAR_BELIEVED_A, BAR_BELIEVED_B];
/// The state estimator's configuration bars of cables A and B.
pub(crate) const BARS_FILTER: [&str; 2] = [BAR_FILTER_A, BAR_FILTER_B];
/// The plant's configuration bars of cables A and B.
pub(crate) const BARS_PLANT: [&str; 2] = [BAR_PLANT_A, BAR_PLANT_B];
/// A link's URDF boxes, below the link's path.
pub(crate) const VISUAL_BOXES: &str = "visual/boxes";
/// A link's URDF cylinders, below the link's path.
pub(crate) const VISUAL_CYLINDERS: &str = "visual/cylinders";
/// A link's URDF spheres, below the link's path.
pub(crate) const VISUAL_SPHERES: &str = "visual/spheres";

/// The entity paths a [`Recorder`](crate::Recorder) logs, besides the URDF's visuals under
/// `world/<link>/visual/…`.
pub const ENTITY_PATHS: [&str; 30] = [
    MODEL,
    WORLD,
    KINGPOST,
    ARM,
    FOREARM,
    CABLES,
    PULLEYS,
    POINTS,
    PAYLOAD,
    TARGET,
    TRAIL,
    HOOKED,
    SLING,
    PLACED,
    PADS,
    LOADS,
    PLOT_ANGLES,
    PLOT_ERRORS,
    PLOT_MOTORS,
    PLOT_TENSIONS,
    PLOT_CONFIGS,
    PLOT_ESTIMATE,
    PLOT_LOADS,
    BAR_BELIEVED_A,
    BAR_BELIEVED_B,
    BAR_FILTER_A,
    BAR_FILTER_B,
    BAR_PLANT_A,
    BAR_PLANT_B,
    EVENTS,
];

/// The path of the visuals of kind `kind` (e.g. [`VISUAL_BOXES`]) of `link` (one of [`LINKS`]).
pub(crate) fn visual(link: &str, kind: &str) -> String {
    format!("{link}/{kind}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_paths_are_the_carrier_links_under_world() {
        for (path, link) in LINKS.iter().zip(CARRIERS) {
            assert_eq!(*path, format!("{WORLD}/{link}"));
        }
    }

    #[test]
    fn bars_are_under_bars_and_paths_are_distinct() {
        for p in BARS_BELIEVED.iter().chain(&BARS_FILTER).chain(&BARS_PLANT) {
            assert!(p.starts_with(&format!("{BARS}/")), "{p}");
        }
        let mut all = ENTITY_PATHS.to_vec();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), ENTITY_PATHS.len(), "duplicate entity path");
    }
}
