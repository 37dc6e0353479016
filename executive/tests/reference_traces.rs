//! The reference traces: `octohil sim --trace` of the paper's scenario for
//! each controller, without and with the default noise, held to recorded
//! hashes (see [`REFERENCE`] for when and why), so that "the results are
//! unchanged" by a speed-up is checked, not assumed.
//!
//! The hash is FNV-1a (64 bits) of the whole CSV file; a change to the
//! model, a law, the noise stream or the trace's format changes it. When a
//! change is meant to change the numbers, run this test, read the new
//! hashes from its failure, and say why in the commit.

mod common;

use common::{octohil, temp};

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// (controller, noise, hash, bytes). Recorded first with the release build
/// at commit 4f27c1d (issue 14's start), and recorded again once, on
/// purpose, when the plant step was rewritten for speed (the twistor's rate
/// grouped, gravity taken straight from its MRP, the zero `v × (m v)` no
/// longer computed, `1/m` multiplied): the same equations, so the numbers
/// move by rounding only, and every cut to the offline loop since is held
/// to these. FDSM's two were recorded again once more (issue 25), when its
/// reaching law took `tanh` and `cosh` from one `exp` each (MATH.md D27):
/// every `sim --json` figure of it moved by at most 2.4e-10 relative, and
/// `sweep` and `compare` print the same tables to the digit.
const REFERENCE: [(&str, &str, u64, usize); 8] = [
    ("fdsm", "off", 0xb152_6d54_a528_b666, 5_835_375),
    ("fdsm", "default", 0x2149_c422_8c3b_79f7, 5_770_890),
    ("lsm", "off", 0x3a41_2196_2f6c_30ef, 5_872_843),
    ("lsm", "default", 0xfebb_c738_0c95_7821, 5_764_652),
    ("fsm", "off", 0x648a_a7f3_4df8_2dcb, 5_871_223),
    ("fsm", "default", 0x54d3_1625_1499_71c8, 5_764_628),
    ("pd", "off", 0x410a_5805_112d_7e25, 5_846_714),
    ("pd", "default", 0x260f_ed01_0a11_7860, 5_776_602),
];

fn check(controller: &str) {
    for (c, noise, hash, len) in REFERENCE.iter().filter(|r| r.0 == controller) {
        let path = temp(&format!("reference-{c}-{noise}.csv"));
        let out = octohil(&[
            "sim",
            "--controller",
            c,
            "--noise",
            noise,
            "--trace",
            &path.display().to_string(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&path).expect("the trace");
        assert_eq!(
            (fnv1a(&bytes), bytes.len()),
            (*hash, *len),
            "{c} with noise {noise}: the trace is no longer the reference (got {:#x})",
            fnv1a(&bytes)
        );
    }
}

#[test]
fn fdsm_traces_are_the_reference() {
    check("fdsm");
}

#[test]
fn lsm_traces_are_the_reference() {
    check("lsm");
}

#[test]
fn fsm_traces_are_the_reference() {
    check("fsm");
}

#[test]
fn pd_traces_are_the_reference() {
    check("pd");
}
