//! Provenance: which floatsim, which MuJoCo and which machine made a report.

use serde::Serialize;

/// What made the results.
#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// floatsim's version (Cargo.toml).
    pub floatsim: String,
    /// The git commit it was built from ("unknown" outside a checkout).
    pub commit: String,
    /// The build: version, commit and a hash of the sources ([`build_id`]).
    pub build: String,
    /// MuJoCo's version.
    pub mujoco: String,
    /// CPU model, from /proc/cpuinfo.
    pub cpu: String,
    /// Logical cores available to the process.
    pub cores: usize,
    /// Operating system (PRETTY_NAME of /etc/os-release) and kernel.
    pub os: String,
}

fn first_value(text: &str, key: &str, sep: char) -> Option<String> {
    text.lines().find_map(|l| {
        let (k, v) = l.split_once(sep)?;
        (k.trim() == key).then(|| v.trim().trim_matches('"').to_string())
    })
}

/// This binary's build, `floatsim VERSION (COMMIT, sources HASH)`: two binaries with the same
/// build compute the same results from the same inputs.
pub fn build_id() -> String {
    format!(
        "floatsim {} ({}, sources {})",
        env!("CARGO_PKG_VERSION"),
        env!("FLOATSIM_GIT_COMMIT"),
        env!("FLOATSIM_SOURCE_HASH")
    )
}

impl Provenance {
    /// This process's.
    pub fn here() -> Self {
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let cpu = first_value(&read("/proc/cpuinfo"), "model name", ':')
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let os = first_value(&read("/etc/os-release"), "PRETTY_NAME", '=')
            .unwrap_or_else(|| std::env::consts::OS.to_string());
        let kernel = read("/proc/sys/kernel/osrelease").trim().to_string();
        Provenance {
            floatsim: env!("CARGO_PKG_VERSION").to_string(),
            commit: env!("FLOATSIM_GIT_COMMIT").to_string(),
            build: build_id(),
            mujoco: crate::mujoco::version(),
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            os: if kernel.is_empty() {
                os
            } else {
                format!("{os}, Linux {kernel}")
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_read_from_their_files_format() {
        let cpuinfo = "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n";
        assert_eq!(
            first_value(cpuinfo, "model name", ':').as_deref(),
            Some("Intel(R) Xeon(R) CPU @ 2.20GHz")
        );
        let os = "NAME=\"Debian GNU/Linux\"\nPRETTY_NAME=\"Debian GNU/Linux 12 (bookworm)\"\n";
        assert_eq!(
            first_value(os, "PRETTY_NAME", '=').as_deref(),
            Some("Debian GNU/Linux 12 (bookworm)")
        );
        let p = Provenance::here();
        assert_eq!(p.mujoco.split('.').count(), 3);
        assert!(p.cores >= 1);
    }
}
