//! Progress of a simulation as the CLI shows it: a redrawn bar on a terminal; where no terminal
//! is attached (CI logs, `2> file`) one line per finished stage with its figures, so that a log
//! reads as a list of stages instead of kilobytes of bar redraws. Ctrl-C stops the run cleanly
//! (the library's stages see `Break`); a second Ctrl-C ends the process with exit code 130.

use deltatwin::scenario::run::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Where progress goes.
enum Sink {
    Bar(ProgressBar),
    Lines,
    Silent,
}

/// Follows the stages of one or more runs.
pub struct StageProgress {
    sink: Sink,
    stop: Arc<AtomicBool>,
    stage: String,
    stage_started: Instant,
    last: Option<(f64, f64)>,
}

impl StageProgress {
    /// `quiet`: nothing is shown. Installs the Ctrl-C handler.
    pub fn new(quiet: bool) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        {
            let stop = stop.clone();
            // Best effort: a handler already installed (a second reporter) keeps the first.
            let _ = ctrlc::set_handler(move || {
                if stop.swap(true, Ordering::SeqCst) {
                    std::process::exit(130);
                }
            });
        }
        let sink = if quiet {
            Sink::Silent
        } else if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(1);
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg:32} [{bar:30}] {pos:>7}/{len:7} ms sim  ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            Sink::Bar(bar)
        } else {
            Sink::Lines
        };
        Self {
            sink,
            stop,
            stage: String::new(),
            stage_started: Instant::now(),
            last: None,
        }
    }

    /// Take one progress report; `Break` once the user pressed Ctrl-C.
    pub fn report(&mut self, p: Progress) -> ControlFlow<()> {
        if p.stage != self.stage {
            self.end_stage();
            self.stage = p.stage.to_string();
            self.stage_started = Instant::now();
            if let Sink::Bar(bar) = &self.sink {
                bar.reset();
                bar.set_length((p.total_s * 1e3).ceil() as u64);
            }
        }
        self.last = Some((p.sim_time_s, p.total_s));
        if let Sink::Bar(bar) = &self.sink {
            bar.set_position((p.sim_time_s * 1e3) as u64);
            let wall = self.stage_started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{} ×{:.1} real time", p.stage, p.sim_time_s / wall));
        }
        if self.stop.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// The stage that was running is over: one line in a log.
    fn end_stage(&mut self) {
        if let (Sink::Lines, Some((sim_s, total_s))) = (&self.sink, self.last.take()) {
            let wall = self.stage_started.elapsed().as_secs_f64();
            eprintln!(
                "{}: {sim_s:.2} of {total_s:.2} s simulated in {wall:.1} s ({:.2}× real time)",
                self.stage,
                sim_s / wall.max(1e-9)
            );
        }
    }

    /// All runs are over: close the bar or write the last stage's line.
    pub fn finish(mut self) {
        self.end_stage();
        if let Sink::Bar(bar) = &self.sink {
            bar.finish_and_clear();
        }
    }
}
