//! Progress of a run on stderr: a bar redrawn in place on a terminal, else plain lines.

/// Progress reporting of a run: a bar redrawn in place on a terminal, else a plain line
/// every tenth of the simulated time.
#[derive(Clone, Debug)]
pub struct Progress {
    name: String,
    terminal: bool,
}

impl Progress {
    /// Progress of the case `name` on stderr.
    pub fn new(name: &str) -> Self {
        use std::io::IsTerminal;
        Self {
            name: name.to_string(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    /// Reports simulated time `t` of `end` after `steps` steps and `secs` of wall time;
    /// `last` is the tenth last reported (plain lines), updated.
    pub(super) fn report(&self, t: f64, end: f64, steps: u64, secs: f64, last: &mut i64) {
        let f = (t / end).clamp(0.0, 1.0);
        let rate = if secs > 0.0 { steps as f64 / secs } else { 0.0 };
        let eta = if f > 0.0 {
            format!("{:.0} s", secs * (1.0 - f) / f)
        } else {
            "?".to_string()
        };
        let text = format!(
            "{}: t = {t:.3e} / {end:.3e} s ({:.0} %), {steps} steps, {rate:.0} steps/s, ETA {eta}",
            self.name,
            100.0 * f
        );
        if self.terminal {
            let width = 30;
            let done = (f * width as f64) as usize;
            eprint!(
                "\r[{}{}] {text}",
                "#".repeat(done),
                " ".repeat(width - done)
            );
            if f >= 1.0 {
                eprintln!();
            }
        } else {
            let tenth = (10.0 * f).floor() as i64;
            if tenth > *last {
                *last = tenth;
                eprintln!("{text}");
            }
        }
    }
}
