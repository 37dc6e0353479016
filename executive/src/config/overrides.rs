//! What the command line sets over the configuration file, applied in one
//! place: each flag given replaces the file's value (or the default), and
//! a flag not given leaves it alone.

use super::schema::{Config, FormulationName, LawName, LinkPrecision, NoisePreset, Policy};

/// The command line's values; `None` and `false` leave the file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `--controller`.
    pub law: Option<LawName>,
    /// `--noise`.
    pub noise: Option<NoisePreset>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--formulation`.
    pub formulation: Option<FormulationName>,
    /// `--rate`.
    pub rate_hz: Option<f64>,
    /// `--duration`.
    pub duration_s: Option<f64>,
    /// `--plant-substeps`.
    pub plant_substeps: Option<u32>,
    /// `--policy`.
    pub policy: Option<Policy>,
    /// `--stop-after`.
    pub stop_after: Option<u64>,
    /// `--respawn` (only ever turns it on).
    pub respawn: bool,
    /// `--priority`.
    pub priority: Option<u8>,
    /// `--cpu`.
    pub cpu: Option<usize>,
    /// `--controller-link`.
    pub controller_link: Option<io::spec::LinkSpec>,
    /// `--plant-link`.
    pub plant_link: Option<io::spec::LinkSpec>,
    /// `--link-precision`.
    pub link_precision: Option<LinkPrecision>,
    /// `--link-pace` (only ever turns it on).
    pub link_pace: bool,
    /// `--spin-us`.
    pub spin_us: Option<u64>,
    /// `--poll-us`.
    pub poll_us: Option<u64>,
    /// `--live [ADDR:PORT]`.
    pub live: Option<std::net::SocketAddr>,
    /// `--live-hz`.
    pub live_hz: Option<f64>,
    /// `--fault SPEC` (schedule forms), after the file's `[[faults]]`.
    pub faults: Vec<super::schema::FaultEntry>,
}

impl Overrides {
    /// Writes every value given over `config`.
    pub fn apply(&self, config: &mut Config) {
        config.faults.extend(self.faults.iter().cloned());
        let s = &mut config.scenario;
        set(&mut config.controller.law, self.law);
        set(&mut s.noise, self.noise);
        set(&mut s.seed, self.seed);
        set(&mut s.formulation, self.formulation);
        set(&mut s.rate_hz, self.rate_hz);
        set(&mut s.duration_s, self.duration_s);
        set(&mut s.plant_substeps, self.plant_substeps);
        let e = &mut config.executive;
        set(&mut e.policy, self.policy);
        set(&mut e.stop_after, self.stop_after);
        e.respawn |= self.respawn;
        set(&mut e.priority, self.priority);
        if self.cpu.is_some() {
            e.cpu = self.cpu;
        }
        if self.controller_link.is_some() {
            e.controller_link.clone_from(&self.controller_link);
        }
        if self.plant_link.is_some() {
            e.plant_link.clone_from(&self.plant_link);
        }
        set(&mut e.link_precision, self.link_precision);
        e.link_pace |= self.link_pace;
        set(&mut e.spin_us, self.spin_us);
        set(&mut e.poll_us, self.poll_us);
        let l = &mut config.logs;
        if self.live.is_some() {
            l.live = self.live;
        }
        if self.live_hz.is_some() {
            l.live_hz = self.live_hz;
        }
    }
}

fn set<T: Copy>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_given_changes_nothing_and_each_flag_lands_on_its_key() {
        let mut c = Config::default();
        Overrides::default().apply(&mut c);
        assert_eq!(c, Config::default());
        let o = Overrides {
            law: Some(LawName::Pd),
            noise: Some(NoisePreset::Off),
            seed: Some(7),
            formulation: Some(FormulationName::NewtonEuler),
            rate_hz: Some(250.0),
            duration_s: Some(2.0),
            plant_substeps: Some(4),
            policy: Some(Policy::Safe),
            stop_after: Some(3),
            respawn: true,
            priority: Some(0),
            cpu: Some(1),
            controller_link: Some("serial:/dev/a".parse().expect("a link")),
            plant_link: Some("slcan:/dev/b".parse().expect("a link")),
            link_precision: Some(LinkPrecision::F32),
            link_pace: true,
            spin_us: Some(100),
            poll_us: Some(40),
            live: Some("127.0.0.1:9000".parse().expect("an address")),
            live_hz: Some(25.0),
            faults: vec![
                crate::config::fault_spec::parse_fault_spec("rotor:2:0.5@1").expect("a fault")
            ],
        };
        o.apply(&mut c);
        assert_eq!(c.faults.len(), 1, "--fault adds to the schedule");
        assert_eq!(
            (c.logs.live.map(|a| a.to_string()), c.logs.live_hz),
            (Some("127.0.0.1:9000".to_string()), Some(25.0))
        );
        let (s, e) = (&c.scenario, &c.executive);
        assert_eq!(c.controller.law, LawName::Pd);
        assert_eq!(
            (s.noise, s.seed, s.formulation),
            (NoisePreset::Off, 7, FormulationName::NewtonEuler)
        );
        assert_eq!((s.rate_hz, s.duration_s, s.plant_substeps), (250.0, 2.0, 4));
        assert_eq!((e.policy, e.stop_after, e.respawn), (Policy::Safe, 3, true));
        assert_eq!((e.priority, e.cpu), (0, Some(1)));
        assert_eq!(e.controller_link, o.controller_link);
        assert_eq!(e.plant_link, o.plant_link);
        assert_eq!((e.link_precision, e.link_pace), (LinkPrecision::F32, true));
        assert_eq!((e.spin_us, e.poll_us), (100, 40));
        // A file's own values stay where no flag is given.
        let mut f = Config::default();
        f.executive.respawn = true;
        f.scenario.seed = 99;
        Overrides::default().apply(&mut f);
        assert!(f.executive.respawn);
        assert_eq!(f.scenario.seed, 99);
    }
}
