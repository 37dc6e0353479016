//! ArduPilot parameters for this vehicle (`scripts/ardupilot/octohil-octaquad.parm`,
//! for `sim_vehicle.py --add-param-file`), written from the model and held
//! to it by a test: the frame, the outputs, the thrust curve, the hover
//! thrust, and rate gains scaled from ArduPilot's compiled defaults
//! (MATH.md D24).
//!
//! **The gains.** ArduPilot's rate loop outputs a roll, pitch and yaw
//! demand in `[-1, 1]` that its mixer adds to each motor's thrust with the
//! frame's factors, normalised to ±0.5; on an X frame every motor's factor
//! has that magnitude, so a demand of 1 gives `Σ 0.5 CT lever` of torque
//! (lever: the rotor's distance from the axis, or its moment coefficient
//! for yaw). Its compiled defaults are tuned for a 450-class quadrotor like
//! the Iris; scaling P, I and D by the Iris's angular acceleration per unit
//! demand over this vehicle's closes the loop gain they close on the Iris.

use plant::rotors::{RotorParams, ROTORS};

use crate::px4::airframe::{px4_rotors, Px4Rotor, IRIS_INERTIA_KG_M2, IRIS_MODEL};

/// ArduPilot Copter's compiled rate-loop defaults
/// (`AC_AttitudeControl_Multi.h`): roll and pitch P, I, D, then yaw's.
pub const DEFAULT_RATE_GAINS: [[f64; 3]; 3] = [
    [0.135, 0.135, 0.0036],
    [0.135, 0.135, 0.0036],
    [0.18, 0.018, 0.0],
];

/// Torque [N·m] about roll, pitch and yaw that a demand of 1 gives on an X
/// frame of `rotors` (PX4's convention, FRD).
#[must_use]
pub fn unit_torque(rotors: &[Px4Rotor]) -> [f64; 3] {
    let sum = |lever: fn(&Px4Rotor) -> f64| rotors.iter().map(|r| 0.5 * r.ct * lever(r)).sum();
    [
        sum(|r| r.py.abs()),
        sum(|r| r.px.abs()),
        sum(|r| r.km.abs()),
    ]
}

/// The Iris's angular acceleration per unit demand over this vehicle's.
#[must_use]
pub fn gain_scale(rotors: &[Px4Rotor], inertia_kg_m2: [f64; 3]) -> [f64; 3] {
    let (iris, this) = (unit_torque(&IRIS_MODEL), unit_torque(rotors));
    core::array::from_fn(|i| (iris[i] / IRIS_INERTIA_KG_M2[i]) / (this[i] / inertia_kg_m2[i]))
}

/// A value with four significant digits, as a parameter file prints it.
fn significant(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// The parameter file's text for a vehicle of `mass_kg` and `inertia_kg_m2`
/// on `rotors`, under `gravity`, with ArduPilot's PWM range.
#[must_use]
pub fn parameter_file(
    rotors: &RotorParams,
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
    gravity: f64,
    pwm_us: (u16, u16),
) -> String {
    let px4 = px4_rotors(rotors);
    let scale = gain_scale(&px4, inertia_kg_m2);
    let hover = crate::px4::airframe::hover_thrust(&px4, mass_kg, gravity);
    let mut out = String::from(
        "# ArduPilot Copter parameters for the octohil coaxial octorotor, written by\n\
         # octohil from its model (executive/src/ardupilot/defaults.rs; MATH.md D24).\n\
         # sim_vehicle.py -v ArduCopter -f octa-quad --model JSON:127.0.0.1 --add-param-file=THIS\n\
         # OCTAQUAD X: motors 1-4 the upper rotors, as [ardupilot] motor_map says.\n\
         FRAME_CLASS 4\nFRAME_TYPE 1\n\
         # Thrust is quadratic in the command (T = CT u^2).\nMOT_THST_EXPO 1.0\n",
    );
    out.push_str(&format!("MOT_THST_HOVER {}\n", significant(hover)));
    // The vertical acceleration loop's output is scaled by the hover
    // thrust, so its default gains (P 0.3, I 1.0, for a hover near 0.35)
    // are about 3x too stiff at 0.13: flown against real ArduPilot SITL the
    // collective oscillated at 6.7 Hz. ArduPilot's tuning guide sets P to
    // the hover thrust and I to twice it.
    out.push_str(&format!(
        "# Vertical acceleration loop scaled to the hover thrust (ArduPilot's tuning guide).\nPSC_ACCZ_P {}\nPSC_ACCZ_I {}\n",
        significant(hover),
        significant(2.0 * hover)
    ));
    out.push_str(&format!(
        "MOT_PWM_MIN {}\nMOT_PWM_MAX {}\n",
        pwm_us.0, pwm_us.1
    ));
    out.push_str(
        "# Rate loop: ArduPilot's defaults times the Iris's authority over this vehicle's.\n",
    );
    for (axis, (name, gains)) in ["RLL", "PIT", "YAW"]
        .iter()
        .zip(DEFAULT_RATE_GAINS)
        .enumerate()
    {
        for (term, g) in ["P", "I", "D"].iter().zip(gains) {
            out.push_str(&format!(
                "ATC_RAT_{name}_{term} {}\n",
                significant(g * scale[axis])
            ));
        }
    }
    for i in 1..=ROTORS {
        out.push_str(&format!("SERVO{i}_FUNCTION {}\n", 32 + i));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn this_vehicle() -> String {
        let c = Config::default();
        let v = &c.vehicle;
        parameter_file(
            &RotorParams::default(),
            v.mass_kg,
            v.inertia_kg_m2,
            v.gravity_mps2,
            (c.ardupilot.pwm_min_us, c.ardupilot.pwm_max_us),
        )
    }

    #[test]
    fn the_authority_against_the_iris() {
        let scale = gain_scale(
            &px4_rotors(&RotorParams::default()),
            [4.586e-3, 4.856e-3, 8.801e-3],
        );
        // 7.70 N·m on 4.586e-3 kg·m² against the Iris's 2.97 on 0.0291.
        let roll = (7.702 / 4.586e-3) / (2.970 / 0.029_125);
        assert!((1.0 / scale[0] - roll).abs() / roll < 1e-3, "{scale:?}");
        assert!(scale.iter().all(|&s| s > 0.0 && s < 1.0), "{scale:?}");
        assert_eq!(significant(0.008_186), "0.008186");
        assert_eq!(significant(12.1), "12.10");
    }

    #[test]
    fn the_shipped_parameter_file_is_the_models() {
        let shipped = include_str!("../../../scripts/ardupilot/octohil-octaquad.parm");
        let want = this_vehicle();
        assert!(
            shipped == want,
            "scripts/ardupilot/octohil-octaquad.parm should read:\n{want}"
        );
    }
}
