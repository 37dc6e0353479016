//! The reference traces: `octohil sim --trace` of the paper's scenario for
//! each controller, without and with the default noise, held to the hashes
//! they had when issue 14's work on the offline loop began, so that "the
//! results are unchanged" by a speed-up is checked, not assumed.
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

/// (controller, noise, hash, bytes), recorded with the release build at
/// commit 4f27c1d (issue 14's start) and unchanged since.
const REFERENCE: [(&str, &str, u64, usize); 8] = [
    ("fdsm", "off", 0x6e1c_79bb_fb7f_9d0a, 5_835_375),
    ("fdsm", "default", 0x690e_4505_a561_1f74, 5_770_890),
    ("lsm", "off", 0x018b_ec74_755a_c392, 5_872_832),
    ("lsm", "default", 0xf6c6_6fe8_92ef_afee, 5_764_652),
    ("fsm", "off", 0x9fa5_86bc_2be8_163f, 5_872_268),
    ("fsm", "default", 0x9db6_1ecc_8401_ee72, 5_764_628),
    ("pd", "off", 0xdc97_d402_79f1_95b6, 5_845_705),
    ("pd", "default", 0xe941_3624_4bfb_960f, 5_776_602),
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
