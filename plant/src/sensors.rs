//! What a flight board's sensors would read, synthesized from the true state:
//! the IMU (accelerometer, gyroscope, magnetometer), the barometer, a GPS
//! fix and a ground-truth record, all in MAVLink's frames through
//! [`crate::ned`].
//!
//! **The instant a sample stands for.** Every sample of cycle k describes the
//! true state at `t_k`, the state the plant has just reached. The
//! accelerometer is the one exception by necessity: specific force depends on
//! the forces, and the command for `[t_k, t_{k+1})` is what the board is about
//! to compute from this very sample, so the accelerometer reads the forces of
//! the step that ended at `t_k` (the command held over it, the disturbance
//! and the ground contact), which is also what a real accelerometer's
//! anti-alias filter would have seen last. The caller supplies that specific
//! force.
//!
//! - **Accelerometer**: specific force `(F − m g) / m` in FRD [m/s²]; at rest
//!   on the ground the normal force makes it read about `−9.81` on z.
//! - **Gyroscope**: body rates in FRD [rad/s].
//! - **Magnetometer**: the Earth field at the home point (strength,
//!   declination, inclination), rotated into FRD [gauss].
//! - **Barometer**: the International Standard Atmosphere at the altitude
//!   above mean sea level [hPa], its pressure altitude, and the temperature
//!   (ISA unless configured) [°C].
//! - **GPS**: latitude and longitude on the local tangent plane at the home
//!   point (accurate to centimetres within kilometres of it), altitude, NED
//!   velocity, ground speed and course.
//!
//! Noise and bias act here on the IMU and barometer, drawn from a seeded
//! generator apart from the pose noise's, so the same seed gives the same
//! samples. Pure: no clock (Unix time is passed in), no I/O, no allocation.

use nalgebra::Vector3;

use crate::dual_quaternion::rotate;
use crate::measurement::{Measurement, NormalStream};
use crate::ned;

/// Equatorial radius of WGS-84 [m], for the local tangent plane.
pub const EARTH_RADIUS_M: f64 = 6_378_137.0;
/// Standard gravity [m/s²], as ISA and MAVLink's milli-g use it.
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// `HIL_SENSOR.fields_updated`: accelerometer (bits 0-2), gyroscope (3-5),
/// magnetometer (6-8), absolute pressure (9), pressure altitude (11) and
/// temperature (12). Bit 10 (differential pressure) is not sent: the model has
/// no airspeed sensor.
pub const FIELDS_UPDATED: u32 = 0x1FF | (1 << 9) | (1 << 11) | (1 << 12);

/// Where the inertial origin is on the Earth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Home {
    /// Latitude [deg].
    pub latitude_deg: f64,
    /// Longitude [deg].
    pub longitude_deg: f64,
    /// Altitude above mean sea level [m].
    pub altitude_m: f64,
}

impl Home {
    /// The flat-earth projection, on the plane tangent at home: the
    /// latitude and longitude [deg] of a point `north_m` north and
    /// `east_m` east of it (a sphere of [`EARTH_RADIUS_M`]; over the few
    /// hundred metres of a flight, far inside a GPS fix's error).
    #[must_use]
    pub fn lat_lon_deg(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let lat0 = self.latitude_deg.to_radians();
        (
            self.latitude_deg + (north_m / EARTH_RADIUS_M).to_degrees(),
            self.longitude_deg + (east_m / (EARTH_RADIUS_M * crate::math::cos(lat0))).to_degrees(),
        )
    }

    /// Its inverse: how far north and east of home [m] a latitude and
    /// longitude [deg] are.
    #[must_use]
    pub fn north_east_m(&self, latitude_deg: f64, longitude_deg: f64) -> (f64, f64) {
        let lat0 = self.latitude_deg.to_radians();
        (
            (latitude_deg.to_radians() - lat0) * EARTH_RADIUS_M,
            (longitude_deg.to_radians() - self.longitude_deg.to_radians())
                * EARTH_RADIUS_M
                * crate::math::cos(lat0),
        )
    }
}

impl Default for Home {
    /// PX4's default simulation home (Zürich).
    fn default() -> Self {
        Self {
            latitude_deg: 47.397_742,
            longitude_deg: 8.545_594,
            altitude_m: 488.0,
        }
    }
}

/// The Earth's magnetic field at home.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EarthField {
    /// Total intensity [gauss].
    pub strength_gauss: f64,
    /// Declination, east of true north positive [deg].
    pub declination_deg: f64,
    /// Inclination, below the horizontal positive [deg].
    pub inclination_deg: f64,
}

impl Default for EarthField {
    /// The field PX4's own World Magnetic Model table (WMM-2020, in
    /// `geo_magnetic_tables.hpp`) gives at the default home: 0.482 G, 3.33°
    /// east, 63.15° down. PX4's EKF2 checks a measured field against that
    /// table to 0.2 G and 20° by default, so this passes its preflight
    /// checks with room.
    fn default() -> Self {
        Self {
            strength_gauss: 0.482,
            declination_deg: 3.33,
            inclination_deg: 63.15,
        }
    }
}

impl EarthField {
    /// The field in NED components [gauss].
    #[must_use]
    pub fn ned(&self) -> Vector3<f64> {
        let (si, ci) = crate::math::sin_cos(self.inclination_deg.to_radians());
        let (sd, cd) = crate::math::sin_cos(self.declination_deg.to_radians());
        let h = self.strength_gauss * ci;
        Vector3::new(h * cd, h * sd, self.strength_gauss * si)
    }
}

/// White noise (1σ) and constant bias of the synthesized sensors.
/// `Default` is none at all; [`SensorNoise::MEMS`] is what a board is fed
/// unless told otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorNoise {
    /// Accelerometer noise [m/s²].
    pub accel_mps2: f64,
    /// Accelerometer bias, FRD [m/s²].
    pub accel_bias_mps2: [f64; 3],
    /// Gyroscope noise [rad/s].
    pub gyro_radps: f64,
    /// Gyroscope bias, FRD [rad/s].
    pub gyro_bias_radps: [f64; 3],
    /// Magnetometer noise [gauss].
    pub mag_gauss: f64,
    /// Barometer noise [hPa].
    pub baro_hpa: f64,
}

impl SensorNoise {
    /// Per-sample levels of a quiet modern MEMS IMU and barometer, no bias
    /// (MATH.md D23): PX4's estimator needs readings that change, and
    /// refuses to arm on a sensor that repeats itself exactly.
    pub const MEMS: Self = Self {
        accel_mps2: 0.02,
        accel_bias_mps2: [0.0; 3],
        gyro_radps: 0.003,
        gyro_bias_radps: [0.0; 3],
        mag_gauss: 0.001,
        baro_hpa: 0.01,
    };
}

/// The IMU's full scale: a reading beyond it saturates there, as a real
/// sensor's does, rather than wrapping in a board's fixed-point sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuRange {
    /// Accelerometer full scale, each axis [m/s²].
    pub accel_mps2: f64,
    /// Gyroscope full scale, each axis [rad/s].
    pub gyro_radps: f64,
}

impl Default for ImuRange {
    /// ±16 g and ±2000 °/s: the scales PX4 SITL stores its samples at, and
    /// the widest of the common flight-board IMUs.
    fn default() -> Self {
        Self {
            accel_mps2: 16.0 * STANDARD_GRAVITY,
            gyro_radps: 2000.0_f64.to_radians(),
        }
    }
}

/// Everything the sensors need besides the state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorParams {
    /// The inertial origin on the Earth.
    pub home: Home,
    /// The magnetic field there.
    pub field: EarthField,
    /// Air temperature [°C]; `None` for ISA at the altitude.
    pub temperature_c: Option<f64>,
    /// Noise and bias.
    pub noise: SensorNoise,
    /// The IMU's full scale.
    pub range: ImuRange,
}

/// ISA pressure at `altitude_m` above mean sea level (troposphere) [Pa].
#[must_use]
pub fn isa_pressure_pa(altitude_m: f64) -> f64 {
    101_325.0 * crate::math::pow(1.0 - 2.255_77e-5 * altitude_m, 5.255_88)
}

/// ISA temperature at `altitude_m` (troposphere) [°C].
#[must_use]
pub fn isa_temperature_c(altitude_m: f64) -> f64 {
    15.0 - 0.0065 * altitude_m
}

/// One IMU and barometer sample, as `HIL_SENSOR` carries it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Specific force, FRD [m/s²].
    pub accel: [f64; 3],
    /// Body rates, FRD [rad/s].
    pub gyro: [f64; 3],
    /// Magnetic field, FRD [gauss].
    pub mag: [f64; 3],
    /// Static pressure [hPa].
    pub abs_pressure_hpa: f64,
    /// Altitude from that pressure [m].
    pub pressure_alt_m: f64,
    /// Temperature [°C].
    pub temperature_c: f64,
}

impl ImuSample {
    /// The sample as the log keeps it (`octohil.SensorSample`, and
    /// `WrenchMessage::sample`): accelerometer, gyroscope, magnetometer,
    /// then static pressure, pressure altitude and temperature.
    #[must_use]
    pub fn logged(&self) -> [f64; 12] {
        let [a, g, m] = [self.accel, self.gyro, self.mag];
        [
            a[0],
            a[1],
            a[2],
            g[0],
            g[1],
            g[2],
            m[0],
            m[1],
            m[2],
            self.abs_pressure_hpa,
            self.pressure_alt_m,
            self.temperature_c,
        ]
    }
}

/// One GPS fix, in `HIL_GPS`'s units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpsFix {
    /// Latitude [deg·1e7].
    pub lat_e7: i32,
    /// Longitude [deg·1e7].
    pub lon_e7: i32,
    /// Altitude above mean sea level [mm].
    pub alt_mm: i32,
    /// Ground speed [cm/s].
    pub vel_cms: u16,
    /// North, east, down velocity [cm/s].
    pub vel_ned_cms: [i16; 3],
    /// Course over ground [cdeg, 0..35999].
    pub cog_cdeg: u16,
    /// Horizontal and vertical dilution of precision [·100].
    pub eph: u16,
    /// See `eph`.
    pub epv: u16,
    /// 3: a 3D fix.
    pub fix_type: u8,
    /// Satellites in view.
    pub satellites_visible: u8,
}

/// The true state in `HIL_STATE_QUATERNION`'s terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundTruth {
    /// `q_{FRD→NED}`, w, x, y, z.
    pub attitude: [f64; 4],
    /// Body rates, FRD [rad/s].
    pub rates: [f64; 3],
    /// Latitude, longitude [deg·1e7] and altitude [mm].
    pub lat_e7: i32,
    /// See `lat_e7`.
    pub lon_e7: i32,
    /// See `lat_e7`.
    pub alt_mm: i32,
    /// NED velocity [cm/s].
    pub vel_ned_cms: [i16; 3],
    /// Specific force, FRD [milli-g].
    pub accel_mg: [i16; 3],
}

/// The sensor suite: its parameters and its noise generator.
#[derive(Clone, Debug)]
pub struct Sensors {
    params: SensorParams,
    field_ned: Vector3<f64>,
    normal: NormalStream,
}

/// Saturating conversion to a MAVLink integer field.
fn to_i16(x: f64) -> i16 {
    libm::round(x).clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

fn to_i32(x: f64) -> i32 {
    libm::round(x).clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

impl Sensors {
    /// Sensors with `params`, their noise seeded by `seed`.
    #[must_use]
    pub fn new(params: SensorParams, seed: u64) -> Self {
        Self {
            params,
            field_ned: params.field.ned(),
            // A stream of its own: the pose noise of the same seed is not reused.
            normal: NormalStream::seeded(seed ^ 0x5E45_0125_0000_0001),
        }
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    fn noisy(&mut self, x: [f64; 3], sigma: f64, bias: [f64; 3]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for i in 0..3 {
            let n = if sigma > 0.0 {
                sigma * self.normal.sample()
            } else {
                0.0
            };
            out[i] = x[i] + bias[i] + n;
        }
        out
    }

    /// The IMU and barometer for `truth`, with `specific_force` the
    /// non-gravitational force per unit mass in the model's body frame (FLU)
    /// [m/s²].
    pub fn imu(&mut self, truth: &Measurement, specific_force: &Vector3<f64>) -> ImuSample {
        let q_ned = ned::attitude_to_ned(&truth.attitude);
        let noise = self.params.noise;
        let accel = ned::body_to_frd(specific_force).into();
        let gyro = ned::body_to_frd(&truth.angular_velocity).into();
        let mag = ned::ned_to_frd(&q_ned, &self.field_ned).into();
        let range = self.params.range;
        let accel = saturate(
            self.noisy(accel, noise.accel_mps2, noise.accel_bias_mps2),
            range.accel_mps2,
        );
        let gyro = saturate(
            self.noisy(gyro, noise.gyro_radps, noise.gyro_bias_radps),
            range.gyro_radps,
        );
        let mag = self.noisy(mag, noise.mag_gauss, [0.0; 3]);
        let altitude = self.altitude_m(truth);
        let abs_pressure_hpa = isa_pressure_pa(altitude) / 100.0 + self.baro_noise();
        ImuSample {
            accel,
            gyro,
            mag,
            abs_pressure_hpa,
            pressure_alt_m: pressure_altitude_m(abs_pressure_hpa * 100.0),
            temperature_c: self
                .params
                .temperature_c
                .unwrap_or_else(|| isa_temperature_c(altitude)),
        }
    }

    fn baro_noise(&mut self) -> f64 {
        let sigma = self.params.noise.baro_hpa;
        if sigma > 0.0 {
            sigma * self.normal.sample()
        } else {
            0.0
        }
    }

    fn altitude_m(&self, truth: &Measurement) -> f64 {
        self.params.home.altitude_m + truth.position.z
    }

    /// Latitude and longitude [deg·1e7] of a model position.
    fn lat_lon_e7(&self, position: &Vector3<f64>) -> (i32, i32) {
        let (lat, lon) = self.params.home.lat_lon_deg(position.y, position.x);
        (to_i32(lat * 1e7), to_i32(lon * 1e7))
    }

    /// The GPS fix of `truth` (noise-free: PX4's estimator weighs it by
    /// `eph`/`epv`).
    #[must_use]
    pub fn gps(&self, truth: &Measurement) -> GpsFix {
        let v_ned = ned::inertial_to_ned(&rotate(&truth.attitude, &truth.velocity));
        let (lat_e7, lon_e7) = self.lat_lon_e7(&truth.position);
        let ground_speed = libm::hypot(v_ned.x, v_ned.y);
        let bearing = libm::atan2(v_ned.y, v_ned.x).to_degrees();
        let course = if bearing < 0.0 {
            bearing + 360.0
        } else {
            bearing
        };
        GpsFix {
            lat_e7,
            lon_e7,
            alt_mm: to_i32(self.altitude_m(truth) * 1000.0),
            vel_cms: libm::round(ground_speed * 100.0).min(f64::from(u16::MAX - 1)) as u16,
            vel_ned_cms: [
                to_i16(v_ned.x * 100.0),
                to_i16(v_ned.y * 100.0),
                to_i16(v_ned.z * 100.0),
            ],
            cog_cdeg: (libm::round(course * 100.0) as u16) % 36_000,
            eph: 30,
            epv: 40,
            fix_type: 3,
            satellites_visible: 12,
        }
    }

    /// The ground truth of `truth`, with `specific_force` as for [`Self::imu`].
    #[must_use]
    pub fn ground_truth(&self, truth: &Measurement, specific_force: &Vector3<f64>) -> GroundTruth {
        let q = ned::attitude_to_ned(&truth.attitude);
        let fix = self.gps(truth);
        let a = ned::body_to_frd(specific_force) * (1000.0 / STANDARD_GRAVITY);
        GroundTruth {
            attitude: [q.w, q.i, q.j, q.k],
            rates: ned::body_to_frd(&truth.angular_velocity).into(),
            lat_e7: fix.lat_e7,
            lon_e7: fix.lon_e7,
            alt_mm: fix.alt_mm,
            vel_ned_cms: fix.vel_ned_cms,
            accel_mg: [to_i16(a.x), to_i16(a.y), to_i16(a.z)],
        }
    }
}

/// Each axis of `x` held to `±full_scale`.
fn saturate(x: [f64; 3], full_scale: f64) -> [f64; 3] {
    x.map(|v| v.clamp(-full_scale, full_scale))
}

/// The specific force over the step that ended at `after` [m/s²], body
/// frame (FLU): the mean inertial acceleration `(v_I(t_k) − v_I(t_{k−1})) / h`
/// less gravity, in the body axes at `t_k`. It holds every force but
/// gravity: the rotors', the disturbance, and the ground's normal force and
/// friction.
#[must_use]
pub fn specific_force(
    velocity_before: &Vector3<f64>,
    after: &Measurement,
    gravity: f64,
    h: f64,
) -> Vector3<f64> {
    let velocity_after = rotate(&after.attitude, &after.velocity);
    let mut acceleration = (velocity_after - velocity_before) / h;
    acceleration.z += gravity;
    crate::dual_quaternion::rotate_inverse(&after.attitude, &acceleration)
}

/// The altitude whose ISA pressure is `pressure_pa` [m].
#[must_use]
pub fn pressure_altitude_m(pressure_pa: f64) -> f64 {
    (1.0 - crate::math::pow(pressure_pa / 101_325.0, 1.0 / 5.255_88)) / 2.255_77e-5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flat_earth_projection_and_its_inverse_undo_each_other() {
        let home = Home::default();
        for (n, e) in [(0.0, 0.0), (3.0, -4.0), (-250.0, 1000.0), (1000.0, 1000.0)] {
            let (lat, lon) = home.lat_lon_deg(n, e);
            let (n2, e2) = home.north_east_m(lat, lon);
            assert!(
                (n2 - n).abs() < 1e-6 && (e2 - e).abs() < 1e-6,
                "{n} {e}: {n2} {e2}"
            );
        }
        // One degree of latitude is R·π/180 north.
        let (n, _) = home.north_east_m(home.latitude_deg + 1.0, home.longitude_deg);
        assert!((n - EARTH_RADIUS_M * core::f64::consts::PI / 180.0).abs() < 1e-6);
    }
    use crate::dual_quaternion::from_rotation_vector;
    use nalgebra::Quaternion;

    fn at_rest(position: Vector3<f64>, attitude: Quaternion<f64>) -> Measurement {
        Measurement {
            position,
            attitude,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }

    fn sensors() -> Sensors {
        Sensors::new(SensorParams::default(), 7)
    }

    #[test]
    fn at_rest_on_the_ground_the_accelerometer_reads_minus_g_on_z() {
        let truth = at_rest(Vector3::zeros(), Quaternion::identity());
        // The normal force holds the vehicle up: specific force +g, body up.
        let s = sensors().imu(&truth, &Vector3::new(0.0, 0.0, 9.81));
        assert_eq!(s.accel, [0.0, 0.0, -9.81]);
        assert_eq!(s.gyro, [0.0, 0.0, 0.0]);
    }

    #[test]
    fn in_free_fall_the_accelerometer_reads_zero() {
        let truth = at_rest(
            Vector3::new(0.0, 0.0, 50.0),
            from_rotation_vector(&Vector3::new(0.4, 0.1, 0.0)),
        );
        let s = sensors().imu(&truth, &Vector3::zeros());
        assert_eq!(s.accel, [0.0, 0.0, 0.0]);
    }

    #[test]
    fn the_barometer_follows_the_standard_atmosphere() {
        // ISA tables: 1013.25 hPa at 0 m, 898.76 at 1000 m, 540.20 at 5000 m.
        assert!((isa_pressure_pa(0.0) - 101_325.0).abs() < 1e-9);
        assert!((isa_pressure_pa(1000.0) - 89_876.0).abs() < 2.0);
        assert!((isa_pressure_pa(5000.0) - 54_020.0).abs() < 5.0);
        assert!((isa_temperature_c(1000.0) - 8.5).abs() < 1e-12);
        let truth = at_rest(Vector3::new(0.0, 0.0, 12.0), Quaternion::identity());
        let s = sensors().imu(&truth, &Vector3::zeros());
        assert!(
            (s.pressure_alt_m - 500.0).abs() < 1e-6,
            "{}",
            s.pressure_alt_m
        );
        assert!((s.abs_pressure_hpa * 100.0 - isa_pressure_pa(500.0)).abs() < 1e-6);
    }

    #[test]
    fn beyond_its_full_scale_a_reading_saturates_and_within_it_is_kept() {
        let mut s = sensors();
        let range = ImuRange::default();
        let mut truth = at_rest(Vector3::zeros(), Quaternion::identity());
        truth.angular_velocity = Vector3::new(50.0, -1.0, 0.0);
        // 20 g up (FLU) reads -16 g on FRD z; 1 g sideways is kept.
        let x = s.imu(&truth, &Vector3::new(0.0, 9.81, 20.0 * STANDARD_GRAVITY));
        assert_eq!(x.accel, [0.0, -9.81, -range.accel_mps2]);
        assert_eq!(x.gyro, [range.gyro_radps, 1.0, 0.0]);
        assert!((range.accel_mps2 - 156.906_4).abs() < 1e-9);
        assert!((range.gyro_radps - 34.906_585).abs() < 1e-6);
    }

    #[test]
    fn the_magnetometer_reads_the_configured_field() {
        let field = EarthField {
            strength_gauss: 0.5,
            declination_deg: 0.0,
            inclination_deg: 60.0,
        };
        let params = SensorParams {
            field,
            ..SensorParams::default()
        };
        let mut s = Sensors::new(params, 1);
        // Nose north, level: FRD = NED.
        let north = from_rotation_vector(&Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
        let m = s
            .imu(&at_rest(Vector3::zeros(), north), &Vector3::zeros())
            .mag;
        assert!((m[0] - 0.25).abs() < 1e-12 && m[1].abs() < 1e-12);
        assert!((m[2] - 0.5 * 60f64.to_radians().sin()).abs() < 1e-12);
        // Nose east: the northward field is on the left, -y FRD.
        let m = s
            .imu(
                &at_rest(Vector3::zeros(), Quaternion::identity()),
                &Vector3::zeros(),
            )
            .mag;
        assert!(m[0].abs() < 1e-12 && (m[1] + 0.25).abs() < 1e-12, "{m:?}");
        let default = EarthField::default().ned().norm();
        assert!((default - 0.482).abs() < 1e-12);
    }

    #[test]
    fn gps_at_home_and_100_m_north_east() {
        let s = sensors();
        let home = s.gps(&at_rest(Vector3::zeros(), Quaternion::identity()));
        assert_eq!(
            (home.lat_e7, home.lon_e7, home.alt_mm),
            (473_977_420, 85_455_940, 488_000)
        );
        assert_eq!((home.fix_type, home.vel_cms), (3, 0));
        assert!(home.satellites_visible >= 6 && home.eph < 100 && home.epv < 100);
        let away = s.gps(&at_rest(
            Vector3::new(100.0, 100.0, 10.0),
            Quaternion::identity(),
        ));
        // 100 m is 8.983e-4° of latitude; of longitude 1/cos(47.4°) more.
        assert_eq!(away.lat_e7 - home.lat_e7, 8983);
        assert!(
            (f64::from(away.lon_e7 - home.lon_e7) - 8983.0 / 47.397_742f64.to_radians().cos())
                .abs()
                < 1.0
        );
        assert_eq!(away.alt_mm, 498_000);
    }

    #[test]
    fn gps_velocity_is_ned_with_its_course() {
        // Nose east, flying forward at 2 m/s, climbing at 1 m/s.
        let truth = Measurement {
            velocity: Vector3::new(2.0, 0.0, 1.0),
            ..at_rest(Vector3::zeros(), Quaternion::identity())
        };
        let fix = sensors().gps(&truth);
        assert_eq!(fix.vel_ned_cms, [0, 200, -100]);
        assert_eq!((fix.vel_cms, fix.cog_cdeg), (200, 9000));
    }

    #[test]
    fn noise_is_seeded_and_bias_is_added() {
        let noise = SensorNoise {
            accel_mps2: 0.1,
            gyro_radps: 0.01,
            gyro_bias_radps: [0.5, 0.0, 0.0],
            ..SensorNoise::default()
        };
        let params = SensorParams {
            noise,
            ..SensorParams::default()
        };
        let truth = at_rest(Vector3::zeros(), Quaternion::identity());
        let a = Sensors::new(params, 3).imu(&truth, &Vector3::zeros());
        let b = Sensors::new(params, 3).imu(&truth, &Vector3::zeros());
        assert_eq!(a, b);
        assert!(a.accel.iter().all(|x| x.abs() > 0.0 && x.abs() < 1.0));
        assert!((a.gyro[0] - 0.5).abs() < 0.1);
        assert_ne!(a, Sensors::new(params, 4).imu(&truth, &Vector3::zeros()));
    }

    #[test]
    fn the_fields_cover_what_is_sent() {
        assert_eq!(FIELDS_UPDATED, 0b1_1011_1111_1111);
    }
}
