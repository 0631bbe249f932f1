//! The bead-chain twin ([`lsms_twin::beads`]) as a plant the loop flies and the validation drives.

use crate::runner::{Driven, Observation, Plant, PlantError, Scene, MAX_SCENE_PATH};
use lsms_twin::beads::BeadTwin;
use nalgebra::Point3;

impl Driven for BeadTwin {
    fn drive(
        &mut self,
        theta: &[f64; 3],
        _theta_dot: &[f64; 3],
        tension: &[f64; 2],
    ) -> Result<(), PlantError> {
        Ok(BeadTwin::drive(self, theta, tension)?)
    }
}

impl Plant for BeadTwin {
    fn dt(&self) -> f64 {
        self.dt()
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError> {
        Ok(BeadTwin::step(self, omega_c)?)
    }
    fn tension(&self) -> [f64; 2] {
        self.state().tension
    }
    fn observe(&self) -> Observation {
        BeadTwin::observation(self)
    }
    fn scene(&self) -> Scene {
        let s = self.state();
        let mut path = [[nalgebra::Vector3::zeros(); MAX_SCENE_PATH]; 2];
        let mut n_path = [0usize; 2];
        for c in 0..2 {
            let pts = self.chain_points(c);
            // Subsample to the scene's capacity, keeping both ends.
            let m = pts.len().min(MAX_SCENE_PATH);
            for i in 0..m {
                let j = if m == 1 {
                    0
                } else {
                    i * (pts.len() - 1) / (m - 1)
                };
                path[c][i] = pts[j];
            }
            n_path[c] = m;
        }
        let fore = self.body_pose(2);
        Scene {
            link_poses: [self.body_pose(0), self.body_pose(1), fore],
            path,
            n_path,
            pulley_contact: s.pulleys.map(|p| p.in_contact),
            tension: s.tension,
            k: (fore * Point3::from(self.k_local())).coords,
            hooked: None,
        }
    }
}
