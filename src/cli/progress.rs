//! Progress of a simulation as the CLI shows it: a redrawn bar on a terminal; where no terminal
//! is attached (CI logs, `2> file`) one line per finished stage with its figures, so that a log
//! reads as a list of stages instead of kilobytes of bar redraws. Ctrl-C stops the run cleanly
//! (the library's stages see `Break`); a second Ctrl-C ends the process with exit code 130.
//! Runs in parallel (a study's variants) get one bar each, or lines prefixed with the variant.

use deltatwin::scenario::run::Progress;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::Mutex;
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
    /// Prefix of the lines and bar messages (a study's variant), empty for a single run.
    label: String,
    stop: Arc<AtomicBool>,
    stage: String,
    stage_started: Instant,
    last: Option<(f64, f64)>,
}

impl StageProgress {
    /// `quiet`: nothing is shown. Installs the Ctrl-C handler.
    pub fn new(quiet: bool) -> Self {
        Self::with(sink(quiet, None), String::new(), ctrl_c_flag())
    }

    fn with(sink: Sink, label: String, stop: Arc<AtomicBool>) -> Self {
        Self {
            sink,
            label,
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
            bar.set_message(format!(
                "{}{} ×{:.1} real time",
                self.label,
                p.stage,
                p.sim_time_s / wall
            ));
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
                "{}{}: {sim_s:.2} of {total_s:.2} s simulated in {wall:.1} s ({:.2}× real time)",
                self.label,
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

/// The flag the Ctrl-C handler sets (a second Ctrl-C exits with 130).
fn ctrl_c_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Best effort: a handler already installed (a second reporter) keeps the first.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    stop
}

/// Where one run's progress goes; `multi` holds the bars of runs shown together.
fn sink(quiet: bool, multi: Option<&MultiProgress>) -> Sink {
    if quiet {
        return Sink::Silent;
    }
    if !std::io::stderr().is_terminal() {
        return Sink::Lines;
    }
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{msg:32} [{bar:30}] {pos:>7}/{len:7} ms sim  ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    Sink::Bar(match multi {
        Some(m) => m.add(bar),
        None => bar,
    })
}

/// Runs going on in parallel, one [`StageProgress`] each, sharing one Ctrl-C flag.
pub struct ParallelProgress {
    runs: Vec<Mutex<StageProgress>>,
}

impl ParallelProgress {
    /// One run per label (`quiet`: nothing is shown). Installs the Ctrl-C handler.
    pub fn new(quiet: bool, labels: &[String]) -> Self {
        let stop = ctrl_c_flag();
        let multi = MultiProgress::new();
        let runs = labels
            .iter()
            .map(|l| {
                let s = sink(quiet, Some(&multi));
                Mutex::new(StageProgress::with(s, format!("[{l}] "), stop.clone()))
            })
            .collect();
        Self { runs }
    }

    /// One progress report of run `k`; `Break` once the user pressed Ctrl-C.
    pub fn report(&self, k: usize, p: Progress) -> ControlFlow<()> {
        // A poisoned lock only means another run's reporter panicked: keep reporting.
        let mut run = self.runs[k].lock().unwrap_or_else(|e| e.into_inner());
        run.report(p)
    }

    /// All runs are over.
    pub fn finish(self) {
        for r in self.runs {
            r.into_inner().unwrap_or_else(|e| e.into_inner()).finish();
        }
    }
}

/// Progress of a computation counted in items (the atlas's rows): a bar on a terminal; in a log
/// a line at every tenth of the work, with the elapsed time. Shared across worker threads.
pub struct CountProgress {
    what: &'static str,
    bar: Option<ProgressBar>,
    lines: bool,
    started: Instant,
    /// The last tenth written as a line.
    tenth: Mutex<usize>,
}

impl CountProgress {
    /// `quiet` (e.g. `--json`): nothing is shown.
    pub fn new(quiet: bool, what: &'static str) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template("{msg:12} [{bar:40}] {pos}/{len}  ETA {eta}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b.set_message(what);
            b
        });
        Self {
            what,
            bar,
            lines: !quiet && !terminal,
            started: Instant::now(),
            tenth: Mutex::new(0),
        }
    }

    /// `done` of `total` items are finished.
    pub fn report(&self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        } else if self.lines && total > 0 {
            let tenth = done * 10 / total;
            let mut last = self.tenth.lock().unwrap_or_else(|e| e.into_inner());
            if tenth > *last {
                *last = tenth;
                eprintln!(
                    "{}: {done} of {total} in {:.1} s",
                    self.what,
                    self.started.elapsed().as_secs_f64()
                );
            }
        }
    }

    pub fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        }
    }
}
