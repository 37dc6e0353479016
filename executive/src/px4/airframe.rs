//! The model's rotor geometry as PX4's control-allocation parameters
//! (`CA_ROTORn_PX/PY/PZ/KM/CT`), so the README's table is computed, not
//! copied: PX4's positions are FRD metres, its rotor axis points up (FRD
//! `(0, 0, -1)`), and `KM` is positive for a rotor turning anticlockwise
//! seen from above, whose moment on the body is `+CT·KM` about FRD z.
//!
//! It also derives what a PX4 user would otherwise tune by hand (MATH.md
//! D24): the rate-loop gain multipliers `MC_*RATE_K` that give this vehicle
//! the loop gain PX4's defaults give the Iris they were tuned on, from the
//! torque PX4's normalised setpoint produces and the inertia, and the hover
//! thrust. The airframe files in `scripts/px4/` are written from here and a
//! test holds them to it.
use plant::nalgebra::{SMatrix, Vector3};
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

/// The Iris that PX4's default rate gains (`MC_ROLLRATE_P` 0.15, ...,
/// `MC_*RATE_K` 1) fly in its SITL: the parameters of PX4's
/// `10015_gazebo-classic_iris` airframe (CT left at PX4's default 6.5 N)
/// as the allocation sees it ...
pub const IRIS_PARAMETERS: [Px4Rotor; 4] = [
    iris(0.1515, 0.245, 0.05, 6.5),
    iris(-0.1515, -0.1875, 0.05, 6.5),
    iris(0.1515, -0.245, -0.05, 6.5),
    iris(-0.1515, 0.1875, -0.05, 6.5),
];

/// ... and as its Gazebo model flies: rotors at (±0.13, ±0.22 | ±0.20) m,
/// motor constant 5.84e-6 N/(rad/s)² to 1100 rad/s (7.07 N), moment
/// constant 0.06 m.
pub const IRIS_MODEL: [Px4Rotor; 4] = [
    iris(0.13, 0.22, 0.06, 5.84e-6 * 1100.0 * 1100.0),
    iris(-0.13, -0.20, 0.06, 5.84e-6 * 1100.0 * 1100.0),
    iris(0.13, -0.22, -0.06, 5.84e-6 * 1100.0 * 1100.0),
    iris(-0.13, 0.20, -0.06, 5.84e-6 * 1100.0 * 1100.0),
];

/// The Iris model's inertia, body axes [kg·m²].
pub const IRIS_INERTIA_KG_M2: [f64; 3] = [0.029_125, 0.029_125, 0.055_225];

const fn iris(px: f64, py: f64, km: f64, ct: f64) -> Px4Rotor {
    Px4Rotor {
        px,
        py,
        pz: 0.0,
        km,
        ct,
    }
}

/// The effectiveness of `rotors` on roll, pitch, yaw torque and thrust
/// along FRD z, per unit command (the rows PX4's planar rotors can reach).
fn effectiveness<const N: usize>(rotors: &[Px4Rotor; N]) -> SMatrix<f64, 4, N> {
    let axis = Vector3::new(0.0, 0.0, -1.0);
    SMatrix::from_fn(|row, j| {
        let r = &rotors[j];
        let moment = r.ct * Vector3::new(r.px, r.py, r.pz).cross(&axis) - r.ct * r.km * axis;
        if row < 3 {
            moment[row]
        } else {
            -r.ct
        }
    })
}

/// The torque [N·m] on roll, pitch and yaw that PX4's normalised torque
/// setpoint 1 gives, when its allocation is built from `parameters` and the
/// vehicle flies `model`: PX4's pseudo-inverse mix, each torque column
/// divided as `ControlAllocationPseudoInverse` does (roll and pitch by the
/// larger of their RMS over half the rotors that act on them, yaw by its
/// largest entry), applied to the model's effectiveness. `None` for a
/// geometry that cannot reach every axis.
#[must_use]
pub fn unit_torque<const N: usize>(
    parameters: &[Px4Rotor; N],
    model: &[Px4Rotor; N],
) -> Option<[f64; 3]> {
    let b = effectiveness(parameters);
    let mut mix = b.transpose() * (b * b.transpose()).try_inverse()?;
    let rms = |col: usize| {
        let acting = mix.column(col).iter().filter(|m| m.abs() > 1e-3).count();
        (mix.column(col).norm_squared() / (acting as f64 / 2.0)).sqrt()
    };
    let roll_pitch = rms(0).max(rms(1));
    let yaw = mix.column(2).max();
    for (col, scale) in [(0, roll_pitch), (1, roll_pitch), (2, yaw)] {
        mix.column_mut(col).unscale_mut(scale);
    }
    let felt = effectiveness(model) * mix;
    Some([felt[(0, 0)], felt[(1, 1)], felt[(2, 2)]])
}

/// `MC_ROLLRATE_K`, `MC_PITCHRATE_K`, `MC_YAWRATE_K` for a vehicle of
/// `inertia` flown by `rotors`: the Iris's angular acceleration per unit
/// setpoint over this vehicle's, so PX4's default P, I and D close the same
/// loop gain on both.
#[must_use]
pub fn rate_gain_multipliers(
    rotors: &[Px4Rotor; ROTORS],
    inertia_kg_m2: [f64; 3],
) -> Option<[f64; 3]> {
    let iris = unit_torque(&IRIS_PARAMETERS, &IRIS_MODEL)?;
    let this = unit_torque(rotors, rotors)?;
    Some(core::array::from_fn(|i| {
        (iris[i] / IRIS_INERTIA_KG_M2[i]) / (this[i] / inertia_kg_m2[i])
    }))
}

/// `MPC_THR_HOVER`: the collective command that carries the weight. With
/// `THR_MDL_FAC = 1` PX4's command is each rotor's share of its `CT`.
#[must_use]
pub fn hover_thrust(rotors: &[Px4Rotor; ROTORS], mass_kg: f64, gravity: f64) -> f64 {
    mass_kg * gravity / rotors.iter().map(|r| r.ct).sum::<f64>()
}

/// PX4's parameters for this vehicle, in the order the airframe files list
/// them: the geometry, the outputs, the derived gains and hover thrust.
#[must_use]
pub fn parameters(
    p: &RotorParams,
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
    gravity: f64,
) -> Option<Vec<(String, String)>> {
    let rotors = px4_rotors(p);
    let k = rate_gain_multipliers(&rotors, inertia_kg_m2)?;
    let hover = hover_thrust(&rotors, mass_kg, gravity);
    let mut out: Vec<(String, String)> = vec![
        ("CA_AIRFRAME".into(), "0".into()),
        ("CA_ROTOR_COUNT".into(), ROTORS.to_string()),
    ];
    for (j, r) in rotors.iter().enumerate() {
        // `+ 0.0` prints a -0.0 as 0.
        for (name, value, decimals) in [
            ("PX", r.px, 4),
            ("PY", r.py, 4),
            ("PZ", r.pz + 0.0, 4),
            ("KM", r.km, 5),
            ("CT", r.ct, 2),
        ] {
            out.push((format!("CA_ROTOR{j}_{name}"), format!("{value:.decimals$}")));
        }
    }
    out.push(("THR_MDL_FAC".into(), "1.0".into()));
    for (name, value) in [
        ("MC_ROLLRATE_K", k[0]),
        ("MC_PITCHRATE_K", k[1]),
        ("MC_YAWRATE_K", k[2]),
    ] {
        out.push((name.into(), format!("{value:.3}")));
    }
    out.push(("MPC_THR_HOVER".into(), format!("{hover:.3}")));
    // PX4 accepts no less; its default 0.12 is nearly this vehicle's hover.
    out.push(("MPC_THR_MIN".into(), "0.05".into()));
    out.push(("COM_RC_IN_MODE".into(), "4".into()));
    Some(out)
}

/// The SITL airframe for PX4's `ROMFS/px4fmu_common/init.d-posix/airframes/`
/// (`scripts/px4/22108_octohil_x8`): `PX4_SIM_MODEL=octohil_x8`
/// selects it, and PX4 then waits for a simulator on TCP 4560.
#[must_use]
pub fn sitl_airframe(parameters: &[(String, String)]) -> String {
    let mut out = String::from(
        "#!/bin/sh\n#\n# @name octohil coaxial octorotor X8 (SITL, simulated by octohil)\n#\n\
         # @type Octorotor Coaxial\n# @class Copter\n#\n\
         # Written by octohil from its model (executive/src/px4/airframe.rs): the\n\
         # geometry of README \"A PX4 board in the loop\", rate gains and hover\n\
         # thrust derived as MATH.md D24 says. Do not edit; change the model.\n\n\
         . ${R}etc/init.d/rc.mc_defaults\n\n\
         # MAV_TYPE_OCTOROTOR\nparam set-default MAV_TYPE 14\n",
    );
    for (name, value) in parameters {
        out.push_str(&format!("param set-default {name} {value}\n"));
    }
    for i in 1..=ROTORS {
        out.push_str(&format!("param set-default PWM_MAIN_FUNC{i} {}\n", 100 + i));
    }
    out
}

/// The same parameters for a board in HITL, as a QGroundControl parameter
/// file (`scripts/px4/octohil-hitl.params`: Parameters, Tools, Load from
/// file), with `SYS_HITL 1` and the HIL outputs.
#[must_use]
pub fn hitl_parameter_file(parameters: &[(String, String)]) -> String {
    let mut out = String::from(
        "# PX4 parameters for the octohil coaxial octorotor X8 in HITL, written by\n\
         # octohil (executive/src/px4/airframe.rs). Load in QGroundControl:\n\
         # Vehicle Setup, Parameters, Tools, Load from file; then reboot.\n\
         # Vehicle-Id\tComponent-Id\tName\tValue\tType\n",
    );
    let mut line = |name: &str, value: &str| {
        // MAV_PARAM_TYPE: 9 a float, 6 an int32.
        let kind = if value.contains('.') { 9 } else { 6 };
        out.push_str(&format!("1\t1\t{name}\t{value}\t{kind}\n"));
    };
    line("SYS_HITL", "1");
    line("MAV_TYPE", "14");
    for (name, value) in parameters {
        line(name, value);
    }
    for i in 1..=ROTORS {
        line(&format!("HIL_ACT_FUNC{i}"), &(100 + i).to_string());
    }
    out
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
    fn this_vehicle() -> Vec<(String, String)> {
        let v = crate::config::Config::default().vehicle;
        parameters(
            &RotorParams::default(),
            v.mass_kg,
            v.inertia_kg_m2,
            v.gravity_mps2,
        )
        .expect("the default vehicle reaches every axis")
    }

    #[test]
    fn pxs_normalised_setpoint_on_the_iris_and_on_this_vehicle() {
        // Figures from an independent numpy reading of PX4's allocator
        // (pinv, then its scaling), on the same inputs.
        let iris_torque = unit_torque(&IRIS_PARAMETERS, &IRIS_MODEL).expect("the Iris");
        for (got, want) in iris_torque.iter().zip([2.9405, 2.5983, 1.4969]) {
            assert!((got - want).abs() < 1e-3, "{iris_torque:?}");
        }
        let this = unit_torque(
            &px4_rotors(&RotorParams::default()),
            &px4_rotors(&RotorParams::default()),
        )
        .expect("this vehicle");
        for (got, want) in this.iter().zip([10.8901, 10.8901, 1.0929]) {
            assert!((got - want).abs() < 1e-3, "{this:?}");
        }
        // A geometry with no yaw authority has no mix.
        let flat = [iris(0.1, 0.1, 0.0, 1.0); 8];
        assert!(unit_torque(&flat, &flat).is_none());
    }

    #[test]
    fn the_derived_gains_and_hover_thrust() {
        let p = this_vehicle();
        let get = |n: &str| {
            p.iter()
                .find(|(k, _)| k == n)
                .and_then(|(_, v)| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        // About 24x the Iris's roll and pitch authority, 4.6x its yaw.
        assert_eq!(get("MC_ROLLRATE_K"), 0.043);
        assert_eq!(get("MC_PITCHRATE_K"), 0.040);
        assert_eq!(get("MC_YAWRATE_K"), 0.218);
        // 1.282 kg on 8 x 12.1 N.
        assert_eq!(get("MPC_THR_HOVER"), 0.130);
        assert_eq!(get("CA_ROTOR_COUNT"), 8.0);
    }

    #[test]
    fn the_shipped_airframe_files_are_the_models() {
        let p = this_vehicle();
        let sitl = include_str!("../../../scripts/px4/22108_octohil_x8");
        let hitl = include_str!("../../../scripts/px4/octohil-hitl.params");
        let (want_sitl, want_hitl) = (sitl_airframe(&p), hitl_parameter_file(&p));
        assert!(
            sitl == want_sitl,
            "scripts/px4/22108_octohil_x8 should read:\n{want_sitl}"
        );
        assert!(
            hitl == want_hitl,
            "scripts/px4/octohil-hitl.params should read:\n{want_hitl}"
        );
    }
}
