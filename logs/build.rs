//! Compiles `proto/octohil.proto` with protox (pure Rust: no `protoc` is
//! needed to build) into the prost types of `logs::schema` and the
//! FileDescriptorSet every log carries in its octohil.* schema records.

use std::path::PathBuf;

use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto");
    let descriptors = protox::compile(["octohil.proto"], ["proto"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    // The logs carry the descriptors without the comments (a fifth of the
    // size, and every log holds them eight times: four schemas, in the data
    // and in the summary); the generated types keep them as their docs.
    let mut lean = descriptors.clone();
    for file in &mut lean.file {
        file.source_code_info = None;
    }
    std::fs::write(out.join("octohil.descriptors.bin"), lean.encode_to_vec())?;
    prost_build::Config::new().compile_fds(descriptors)?;
    Ok(())
}
