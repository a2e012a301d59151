//! The launch files of `launch_configs/`, built into the library, so `valvetrack run` and an installed
//! `valvetrack` find them without the source tree.

use crate::error::LaunchError;
use crate::file::LaunchFile;

/// (name, text) of every launch file in `launch_configs/`.
pub const BUILTIN_LAUNCH_FILES: [(&str, &str); 4] = [
    ("single_case", include_str!("../../../launch_configs/single_case.yaml")),
    ("cohort", include_str!("../../../launch_configs/cohort.yaml")),
    ("worker", include_str!("../../../launch_configs/worker.yaml")),
    ("replay_target", include_str!("../../../launch_configs/replay_target.yaml")),
];

impl LaunchFile {
    /// The built-in launch file `name` (`single_case`, `cohort`, `worker`, `replay_target`).
    pub fn builtin(name: &str) -> Result<LaunchFile, LaunchError> {
        let (_, text) =
            BUILTIN_LAUNCH_FILES.iter().find(|(n, _)| *n == name).ok_or_else(|| LaunchError::BadArgument {
                origin: "built-in launch files".to_string(),
                message: format!(
                    "no launch file `{name}`; built in: {}",
                    BUILTIN_LAUNCH_FILES.map(|(n, _)| n).join(", ")
                ),
            })?;
        LaunchFile::from_str(text, &format!("launch_configs/{name}.yaml (built in)"))
    }
}
