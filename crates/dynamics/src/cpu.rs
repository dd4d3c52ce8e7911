//! The CPU features a build assumes. x86-64 builds take the x86-64-v3
//! level (`.cargo/config.toml`): the step's small fixed-size arithmetic
//! vectorises 4 wide. A binary built so and started on an older CPU would
//! die of an illegal instruction somewhere in the physics; the binaries
//! call [`check`] first and say what is missing instead.

/// The features this build was compiled to assume that the CPU it runs on
/// lacks (empty when it has them all, and on other architectures).
pub fn missing_cpu_features() -> Vec<&'static str> {
    #[allow(unused_mut)]
    let mut missing = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! check {
            ($($f:tt),*) => {
                $(
                    if cfg!(target_feature = $f) && !std::arch::is_x86_feature_detected!($f) {
                        missing.push($f);
                    }
                )*
            };
        }
        check!("avx", "avx2", "fma", "bmi1", "bmi2", "lzcnt", "movbe", "f16c");
    }
    missing
}

/// `Err` with what a binary prints when [`missing_cpu_features`] is not
/// empty.
pub fn check() -> Result<(), String> {
    let missing = missing_cpu_features();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(missing_cpu_features_message(&missing))
    }
}

fn missing_cpu_features_message(missing: &[&str]) -> String {
    format!(
        "this build assumes the CPU features {} that this CPU lacks; build for this CPU with \
         CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUSTFLAGS=\"-C target-cpu=native\" (see .cargo/config.toml)",
        missing.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_cpu_has_every_feature_the_build_assumes() {
        // With the workspace's .cargo/config.toml that is x86-64-v3; the
        // binaries would refuse to start otherwise.
        if let Err(e) = check() {
            panic!("{e}");
        }
        assert!(missing_cpu_features().is_empty());
        assert!(missing_cpu_features_message(&["avx2", "fma"]).contains("avx2, fma"));
    }
}
