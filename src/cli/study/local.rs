//! The local study (`deltatwin study FILE …` without a subcommand): plan, every variant on the
//! local cores, merge, into a directory of its own unless `--out` names one.
//!
//! May use [`deltatwin::study`] (plan + one shard of all + merge: the same bytes as any
//! sharding) and the shared parts of [`super`].

use super::args::LocalArgs;
use super::{ShardProgress, design, make_plant, pool, summary_text};
use crate::cli::{CliError, CliResult, emit};
use deltatwin::scenario::LoadedScenario;
use deltatwin::scenario::run::Progress;
use deltatwin::study::{self, DesignRequest, Manifest, RunSettings};
use std::path::Path;

pub(super) fn local(a: LocalArgs) -> CliResult {
    let (base, request, settings) = design(&a.design)?;
    let keys = match &request {
        DesignRequest::Grid(v) => v.iter().map(|v| v.key.clone()).collect::<Vec<_>>(),
        DesignRequest::Sampled { spread, .. } => spread.iter().map(|s| s.key.clone()).collect(),
        DesignRequest::Named(_) => vec![study::plan::WHATIF_KEY.to_string()],
    };
    // Without --out, each plan gets its own folder (the keys and the plan's digest): running
    // the same study again resumes it, another one does not meet the first one's results.
    let dir = match a.out.clone() {
        Some(d) => d,
        None => {
            let digest = study::plan::plan(&base, &request, settings)
                .map_err(CliError::from_fault)?
                .digest;
            let dir = study::default_dir(&base, &keys);
            let name = dir.file_name().map(|n| n.to_string_lossy().into_owned());
            dir.with_file_name(format!("{}_{}", name.unwrap_or_default(), &digest[..8]))
        }
    };
    let (r, summary) = run_local(&base, &request, settings, &dir, a.threads, a.json)?;
    emit(a.json, &r, || summary_text(&r, &dir))?;
    // As `deltatwin run`: an interrupted study has written what it has, and says so.
    if !summary.complete {
        std::process::exit(130);
    }
    Ok(())
}

/// A local study into `dir` on `threads` workers (default: one per core), with progress bars
/// unless `quiet`.
pub(crate) fn run_local(
    base: &LoadedScenario,
    request: &DesignRequest,
    settings: RunSettings,
    dir: &Path,
    threads: Option<u16>,
    quiet: bool,
) -> Result<(study::StudyReport, study::ShardSummary), CliError> {
    let shown = ShardProgress::new(quiet);
    let progress = |j: usize, p: Progress| shown.report(j, p);
    let mut on_pending = |m: &Manifest, todo: &[usize]| shown.start(m, todo);
    let (r, summary) = pool(threads.map(usize::from))?
        .install(|| {
            study::local(
                base,
                request,
                settings,
                dir,
                &make_plant,
                &progress,
                &mut on_pending,
            )
        })
        .map_err(CliError::from_fault)?;
    shown.finish();
    Ok((r, summary))
}
