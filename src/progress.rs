//! Progress lines on stderr, one mechanism for every long command (indicatif): a bar with its
//! rate and time left while a run, a validation or a study goes, on a terminal only (hidden when
//! stderr is a file or a pipe, so logs and scripts see only the one result).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A bar of `total` steps of `unit` labelled `label`; hidden unless stderr is a terminal.
pub(crate) fn bar(total: u64, label: &str, unit: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    let template =
        format!("{{msg}} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} {unit}  ETA {{eta}}");
    b.set_style(
        ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(label.to_string());
    b
}

/// A bar of a fraction in [0, 1] (shown in percent), for work that reports how far it is.
pub(crate) fn fraction_bar(label: &str) -> ProgressBar {
    bar(1000, label, "‰")
}
