//! Constants a WGSL kernel shares with its CPU twin, written once, in Rust, and declared in
//! front of the shader's source when it is compiled, so the two implementations cannot drift
//! apart (InfiniTAM's CPU and CUDA engines include one header of shared constants the same way).

/// `source` with `const NAME: u32 = VALUEu;` declared in front of it for each of `constants`,
/// one per line, in order: error lines of the compiled text count those lines first.
pub fn with_constants(constants: &[(&str, u32)], source: &str) -> String {
    let mut text: String = constants
        .iter()
        .map(|(name, value)| format!("const {name}: u32 = {value}u;\n"))
        .collect();
    text.push_str(source);
    text
}
