//! Terminal conventions: `--json`, `--quiet`, colours only when stdout is a
//! terminal, and a progress bar on stderr (only on a terminal, shown once
//! the work has taken more than a second).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::Cell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How a command talks to the terminal.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ui {
    /// The JSON summary is the only output on stdout.
    pub json: bool,
    /// Nothing on stdout but what was asked for (errors still go to stderr).
    pub quiet: bool,
    /// ANSI colours on stdout.
    pub color: bool,
    /// A progress bar may be drawn on stderr.
    pub progress: bool,
}

impl Ui {
    /// The conventions for these flags on this process's terminals.
    pub fn new(json: bool, quiet: bool) -> Self {
        Self {
            json,
            quiet,
            color: std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
            progress: !json && !quiet && std::io::stderr().is_terminal(),
        }
    }

    fn paint(&self, code: &str, s: &str) -> String {
        if self.color {
            format!("\x1b[{code}m{s}\x1b[0m")
        } else {
            s.to_string()
        }
    }

    /// Bold text.
    pub fn bold(&self, s: &str) -> String {
        self.paint("1", s)
    }

    /// A warning (yellow).
    pub fn warn(&self, s: &str) -> String {
        self.paint("33", s)
    }

    /// A progress bar over `n` jobs.
    pub fn progress(&self, n: u64, message: &'static str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(message);
        Progress {
            bar,
            start: Instant::now(),
            shown: Cell::new(false),
            enabled: self.progress,
        }
    }
}

/// A progress bar that appears after one second of work.
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: Cell<bool>,
    enabled: bool,
}

impl Progress {
    /// One more job done.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        if self.enabled && !self.shown.get() && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown.set(true);
        }
    }

    /// Removes the bar.
    pub fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}
