//! The x86-64 level this build assumes, checked against the CPU.
//!
//! The workspace builds for `x86-64-v2` (`.cargo/config.toml`): the kernel
//! uses SSSE3's byte shuffle, and LLVM may use any SSE4 or POPCNT
//! instruction anywhere. On an older CPU (or a VM whose emulated CPU is
//! TCG's default `qemu64`) such a binary dies of an illegal instruction,
//! with no word of why. [`check`] reads the CPU's flags from
//! `/proc/cpuinfo` at start-up and names what is missing instead. It is a
//! best effort: it runs after the program's start-up code, which is plain
//! enough in practice, and says nothing where `/proc/cpuinfo` cannot be
//! read. (`is_x86_feature_detected!` cannot serve: in a build that enables
//! a feature it answers "yes" at compile time.)

/// The `/proc/cpuinfo` flag of each feature the build enables.
pub fn required() -> Vec<&'static str> {
    let mut v = Vec::new();
    if cfg!(target_feature = "ssse3") {
        v.push("ssse3");
    }
    if cfg!(target_feature = "sse4.1") {
        v.push("sse4_1");
    }
    if cfg!(target_feature = "sse4.2") {
        v.push("sse4_2");
    }
    if cfg!(target_feature = "popcnt") {
        v.push("popcnt");
    }
    v
}

/// Of `required`, the flags missing from the first `flags` line of a
/// `/proc/cpuinfo` text; `None` when it has no such line.
pub fn missing<'a>(cpuinfo: &str, required: &[&'a str]) -> Option<Vec<&'a str>> {
    let flags = cpuinfo.lines().find_map(|l| {
        l.strip_prefix("flags")
            .map(|r| r.trim_start().trim_start_matches(':'))
    })?;
    let have: Vec<&str> = flags.split_whitespace().collect();
    Some(
        required
            .iter()
            .copied()
            .filter(|f| !have.contains(f))
            .collect(),
    )
}

/// `Err` with a message naming the missing features, when this CPU lacks
/// any that the build uses; `Ok` otherwise or when it cannot tell.
pub fn check() -> Result<(), String> {
    let required = required();
    if required.is_empty() {
        return Ok(());
    }
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return Ok(());
    };
    match missing(&info, &required) {
        Some(m) if !m.is_empty() => Err(format!(
            "this build is for x86-64-v2 CPUs and this one lacks {}; rebuild for \
             baseline x86-64 with RUSTFLAGS=\"\" cargo build --release -p laserline",
            m.join(", ")
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const QEMU64: &str = "processor\t: 0\nmodel name\t: QEMU Virtual CPU version 2.5+\n\
        flags\t\t: fpu de pse tsc msr pae mce cx8 apic sep mtrr pge mca cmov pat pse36 \
        clflush mmx fxsr sse sse2 syscall nx lm nopl pni cx16 x2apic hypervisor lahf_lm\n";
    const NEHALEM: &str = "flags\t\t: fpu sse sse2 ssse3 cx16 sse4_1 sse4_2 popcnt lahf_lm\n";

    #[test]
    fn names_what_an_old_cpu_lacks() {
        let need = ["ssse3", "sse4_1", "sse4_2", "popcnt"];
        assert_eq!(missing(QEMU64, &need), Some(need.to_vec()));
        assert_eq!(missing(NEHALEM, &need), Some(vec![]));
        // "sse4_1" is not found inside "sse4_1x", nor "sse" inside "sse2".
        assert_eq!(
            missing("flags : sse4_1x sse2\n", &["sse4_1", "sse"]),
            Some(vec!["sse4_1", "sse"])
        );
        assert_eq!(missing("processor : 0\n", &need), None);
    }

    #[test]
    fn this_build_runs_on_this_cpu() {
        // The test binary is built like the app; it runs here, so the check
        // must pass here.
        assert_eq!(check(), Ok(()));
    }
}
