//! The model's rotor geometry as PX4's control-allocation parameters
//! (`CA_ROTORn_PX/PY/PZ/KM/CT`), so the README's table is computed, not
//! copied: PX4's positions are FRD metres, its rotor axis points up (FRD
//! `(0, 0, -1)`), and `KM` is positive for a rotor turning anticlockwise
//! seen from above, whose moment on the body is `+CT·KM` about FRD z.

use plant::rotors::{RotorParams, ROTORS, YAW_SIGN};

/// One rotor's PX4 parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Px4Rotor {
    /// `CA_ROTORn_PX` [m], forward.
    pub px: f64,
    /// `CA_ROTORn_PY` [m], right.
    pub py: f64,
    /// `CA_ROTORn_PZ` [m], down.
    pub pz: f64,
    /// `CA_ROTORn_KM` [m]: moment per newton of thrust, signed by the sense
    /// of rotation.
    pub km: f64,
    /// `CA_ROTORn_CT` [N]: thrust at full command (`T = CT u²`).
    pub ct: f64,
}

/// PX4's parameters for model rotor `j` (0-based), which PX4 calls rotor
/// `j` under the identity motor map.
#[must_use]
pub fn px4_rotor(p: &RotorParams, j: usize) -> Px4Rotor {
    let r = p.rotor_position(j);
    Px4Rotor {
        px: r.x,
        py: -r.y,
        pz: -r.z,
        // The model's +1 turns clockwise seen from above: PX4's KM < 0.
        km: -YAW_SIGN[j] * p.moment_coefficient_m,
        ct: p.max_thrust_n(),
    }
}

/// All eight.
#[must_use]
pub fn px4_rotors(p: &RotorParams) -> [Px4Rotor; ROTORS] {
    core::array::from_fn(|j| px4_rotor(p, j))
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::nalgebra::Vector3;
    use plant::rotors::RotorModel;

    /// PX4's moment and thrust of one rotor at command u = 1, FRD:
    /// `thrust = CT·axis`, `moment = CT (p × axis) − CT·KM·axis`.
    fn px4_wrench(r: &Px4Rotor) -> (Vector3<f64>, Vector3<f64>) {
        let axis = Vector3::new(0.0, 0.0, -1.0);
        let p = Vector3::new(r.px, r.py, r.pz);
        (r.ct * axis, r.ct * p.cross(&axis) - r.ct * r.km * axis)
    }

    #[test]
    fn px4s_effectiveness_of_each_rotor_is_the_models() {
        let params = RotorParams::default();
        let model = RotorModel::try_new(params).expect("valid");
        for j in 0..ROTORS {
            let (f, m) = px4_wrench(&px4_rotor(&params, j));
            let mut thrust = [0.0; ROTORS];
            thrust[j] = params.max_thrust_n();
            let w = model.forward(&thrust);
            // FRD to FLU: (x, -y, -z).
            let (f_flu, m_flu) = (Vector3::new(f.x, -f.y, -f.z), Vector3::new(m.x, -m.y, -m.z));
            assert!(
                (f_flu - w.re).norm() < 1e-12,
                "rotor {j}: {f_flu} vs {}",
                w.re
            );
            assert!(
                (m_flu - w.du).norm() < 1e-12,
                "rotor {j}: {m_flu} vs {}",
                w.du
            );
        }
    }

    #[test]
    fn the_readme_gives_these_parameters() {
        let readme = include_str!("../../../README.md");
        let arms = ["front-left", "rear-left", "rear-right", "front-right"];
        for (j, r) in px4_rotors(&RotorParams::default()).iter().enumerate() {
            let level = if j % 2 == 0 { "upper" } else { "lower" };
            let row = format!(
                "| {j} | {} ({level}) | {} | {:.4} | {:.4} | 0 | {} |",
                j + 1,
                arms[j / 2],
                r.px,
                r.py,
                r.km
            );
            assert!(readme.contains(&row), "README lacks the row {row}");
        }
        let ct = RotorParams::default().max_thrust_n();
        assert!((ct - 12.1).abs() < 1e-9);
        assert!(readme.contains("`CA_ROTORn_CT = 12.1`"));
    }
}
