//! Progress on the terminal: a counting bar (samples, candidates) and a spinner for work
//! without a count, both on standard error, only when it is a terminal and `--quiet` is off.

use std::io::IsTerminal;

/// The progress bar of a sweep (and of `compare --sweep`): on stderr when it is a terminal and
/// `quiet` is off, else none.
pub(crate) fn progress_bar(total: u64, done: u64, quiet: bool) -> Option<indicatif::ProgressBar> {
    counting_bar(total, done, quiet, "samples")
}

/// A progress bar that counts `unit` (`samples`, `candidates`) in whole units per second, on
/// stderr when it is a terminal and `quiet` is off, else none.
/// A spinner on standard error naming the work and the time spent (`⠋ tune · validation …
/// · 00:00:03`), for long work without a count; only on a terminal and without `quiet`, as
/// [`counting_bar`]. Ticks by itself; `finish_and_clear` when the work ends.
pub(crate) fn spinner(quiet: bool, what: &str) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} · {elapsed_precise}")
            .expect("a valid template"),
    );
    bar.set_message(what.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    Some(bar)
}

pub(crate) fn counting_bar(
    total: u64,
    done: u64,
    quiet: bool,
    unit: &'static str,
) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{wide_bar}}] {{pos}}/{{len}} {unit} · {{rate}} · ETA {{eta}}"
        ))
        .expect("a valid template")
        .with_key(
            "rate",
            move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0} {unit}/s", s.per_sec());
            },
        )
        .progress_chars("=> "),
    );
    bar.set_position(done);
    bar.reset_eta();
    Some(bar)
}
