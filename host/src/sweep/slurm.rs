//! `--emit-slurm`: a Slurm job-array script, one array task per case. Task k runs
//! `sionne sweep SWEEP --out DIR --task k`, which writes exactly case k's folder (the same
//! folder a local run writes); `--collect` then gathers the results. The `#SBATCH` lines
//! are comments to bash, so the script also runs without Slurm:
//! `SLURM_ARRAY_TASK_ID=3 bash DIR/sweep.slurm`.
//!
//! The script names the binary, the sweep file and the output folder by absolute path
//! (a cluster job starts elsewhere): it belongs to this machine, unlike the case folders.

use super::spec::Spec;
use std::path::Path;

/// The script's file name in the output folder.
pub const SCRIPT: &str = "sweep.slurm";

/// `s` quoted for bash (single quotes).
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The job-array script for `spec` with `cases` cases, run by `binary` (overridden by
/// `SIONNE` when the script runs), the sweep named by `sweep` (an absolute path or a
/// shipped name), the output folder `out` (absolute).
#[must_use]
pub fn script(spec: &Spec, cases: usize, binary: &str, sweep: &str, out: &Path) -> String {
    let job: String = spec
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let out_s = out.display().to_string();
    format!(
        "#!/usr/bin/env bash\n\
         # The sionne sweep '{name}' ({cases} cases) as a Slurm job array: task k runs case k.\n\
         #   submit:   sbatch {script}\n\
         #   then:     sionne sweep {sweep_q} --out {out_q} --collect\n\
         #   no Slurm: SLURM_ARRAY_TASK_ID=k bash {script}\n\
         #SBATCH --job-name=sionne-{job}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={threads}\n\
         #SBATCH --output={out_s}/slurm-%A_%a.out\n\
         set -euo pipefail\n\
         SIONNE=\"${{SIONNE:-{binary_q}}}\"\n\
         : \"${{SLURM_ARRAY_TASK_ID:?is not set: submit with sbatch, or set it to a case index (0-{last})}}\"\n\
         exec \"$SIONNE\" sweep {sweep_q} --out {out_q} --task \"$SLURM_ARRAY_TASK_ID\" --quiet\n",
        name = spec.name,
        script = quote(&out.join(SCRIPT).display().to_string()),
        sweep_q = quote(sweep),
        out_q = quote(&out_s),
        last = cases.saturating_sub(1),
        threads = spec.threads,
        binary_q = binary.replace('\\', "\\\\").replace('"', "\\\"").replace('$', "\\$").replace('`', "\\`"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_has_the_array_and_the_task_line() {
        let spec = super::super::spec::load("ci-plug").expect("shipped");
        let s = script(&spec, 4, "/opt/sionne", "ci-plug", Path::new("/data/o'ut"));
        assert!(s.contains("#SBATCH --array=0-3\n"), "{s}");
        assert!(s.contains("#SBATCH --cpus-per-task=1\n"));
        assert!(s.contains("#SBATCH --job-name=sionne-ci-plug\n"));
        assert!(s.contains("#SBATCH --output=/data/o'ut/slurm-%A_%a.out\n"));
        assert!(s.contains("SIONNE=\"${SIONNE:-/opt/sionne}\"\n"));
        assert!(s.contains(
            "exec \"$SIONNE\" sweep 'ci-plug' --out '/data/o'\\''ut' --task \"$SLURM_ARRAY_TASK_ID\" --quiet\n"
        ));
    }
}
