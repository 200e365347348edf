//! Rerun recordings (`.rrd`): the only module that talks to the `rerun` crate.
//!
//! Owns the entity-path layout and the timeline. May use [`crate::model`] (to draw the machine's
//! bodies from their URDF visuals) and nalgebra; takes everything else as plain slices, so it does
//! not depend on the simulator's types.
//!
//! ## Layout (stable entity paths; tests and users rely on them)
//! - `machine/<body>`: a body's world pose over time (`Transform3D`), its URDF visuals as static
//!   shapes under `machine/<body>/visual_<k>`;
//! - `payload/...`: payload bodies (humanoid, foot segments), same scheme;
//! - `signals/<group>/<quantity>_<unit>`: time series (`Scalars`) on the `sim_time` timeline;
//!   series sharing a time base are one entity with one line each ([`Recorder::log_series_group`]:
//!   one time column for the group): `signals/accel/x_mps2` (target, platform; likewise y, z),
//!   `signals/slider/{setpoint_m, position_m, force_n, accel_mps2}` and
//!   `signals/link/axial_force_n` (chains 1, 2, 3), `signals/cardan/<k>/force_n` and
//!   `moment_nm` (slider-side cardan reaction in the actuator frame, x y z),
//!   `signals/edge/accel_mps2` (every edge accelerometer, named `X_y+` …);
//! - `spectra/<name>_<unit>`: spectra as static bar charts with a frequency abscissa (Hz);
//! - `results/...`: the protocol's own result as static bar charts (crosstalk, edge
//!   differences, rocking phase, harmonics), the tolerance band beside the spectra under
//!   `spectra/tolerance/...` (see `crate::scenario::run::record_results`);
//! - `report/<name>`: markdown documents (thesis comparison tables).
//!
//! Time: one duration timeline `sim_time` (seconds of simulated time); the wall-clock column is
//! disabled so that the same run gives the same recording content.
//!
//! The layout the viewer opens on is [`blueprint`]'s, sent with every recording.
//!
//! ## Atomicity
//! The stream is written to `<name>.rrd.partial` beside the target and renamed on
//! [`Recorder::finish`]. [`Recorder::finish_incomplete`] flushes and renames to the target too
//! (an interrupted run leaves a valid, shorter `.rrd`); a recorder dropped without either leaves
//! only the `.partial` file, never a half-written target.

pub mod blueprint;

use crate::model::{Machine, Shape};
use nalgebra::Isometry3;
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The timeline all time series use.
pub const TIMELINE: &str = "sim_time";

/// Errors of the recording module.
#[derive(Debug, Error)]
pub enum RecordError {
    #[error("cannot create recording {path}: {message}")]
    Create { path: PathBuf, message: String },
    #[error("cannot log `{entity}`: {message}")]
    Log { entity: String, message: String },
    #[error("cannot finish recording {path}: {message}")]
    Finish { path: PathBuf, message: String },
    #[error("`{entity}`: {times} time stamps but {values} values")]
    Length {
        entity: String,
        times: usize,
        values: usize,
    },
}

/// An open recording.
pub struct Recorder {
    rec: RecordingStream,
    partial: PathBuf,
    target: PathBuf,
}

fn log_err(entity: &str, e: impl std::fmt::Display) -> RecordError {
    RecordError::Log {
        entity: entity.to_string(),
        message: e.to_string(),
    }
}

fn check_len(entity: &str, times: usize, values: usize) -> Result<(), RecordError> {
    if times == values {
        Ok(())
    } else {
        Err(RecordError::Length {
            entity: entity.into(),
            times,
            values,
        })
    }
}

fn vec3f(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quatf(q: &nalgebra::UnitQuaternion<f64>) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

fn color(rgba: [f64; 4]) -> rerun::Color {
    let c = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    rerun::Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

impl Recorder {
    /// Open a recording that will be written to `path` (`.rrd`). `recording_name` is shown in the
    /// viewer; the recording id is derived from it so that the same run gives the same file.
    pub fn create(path: impl AsRef<Path>, recording_name: &str) -> Result<Self, RecordError> {
        let target = path.as_ref().to_path_buf();
        let mut partial = target.clone().into_os_string();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| RecordError::Create {
                path: target.clone(),
                message: e.to_string(),
            })?;
        }
        let rec = RecordingStreamBuilder::new("deltatwin")
            .recording_id(format!("deltatwin-{recording_name}"))
            .recording_name(recording_name)
            .save(&partial)
            .map_err(|e| RecordError::Create {
                path: target.clone(),
                message: e.to_string(),
            })?;
        rec.set_log_time_enabled(false);
        rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(|e| log_err("/", e))?;
        Ok(Self {
            rec,
            partial,
            target,
        })
    }

    /// The underlying stream, for logging needs this module does not cover.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Draw every body of the machine under `machine/<body>` from its URDF visuals (static), and
    /// put each body at its home pose.
    pub fn log_machine(&self, machine: &Machine) -> Result<(), RecordError> {
        for body in &machine.bodies {
            let entity = format!("machine/{}", body.name);
            // Temporal at t = 0, not static: a static Transform3D would shadow the run's poses.
            self.log_poses(&entity, &[0.0], std::slice::from_ref(&body.home))?;
            for (k, v) in body.visuals.iter().enumerate() {
                let ve = format!("{entity}/visual_{k}");
                self.log_pose_static(&ve, &v.origin)?;
                let c = color(v.rgba);
                let r = match v.shape {
                    Shape::Box { size_m } => self.rec.log_static(
                        ve.as_str(),
                        &rerun::Boxes3D::from_sizes([[
                            size_m[0] as f32,
                            size_m[1] as f32,
                            size_m[2] as f32,
                        ]])
                        .with_colors([c]),
                    ),
                    Shape::Cylinder { radius_m, length_m } => self.rec.log_static(
                        ve.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [length_m as f32],
                            [radius_m as f32],
                        )
                        .with_colors([c]),
                    ),
                    Shape::Sphere { radius_m } => self.rec.log_static(
                        ve.as_str(),
                        &rerun::Ellipsoids3D::from_radii([radius_m as f32]).with_colors([c]),
                    ),
                };
                r.map_err(|e| log_err(&ve, e))?;
            }
        }
        Ok(())
    }

    /// A small sphere (radius m) drawn at an entity's origin, static; it follows the poses of
    /// the parent entity (payload segments, sensors).
    pub fn log_marker(
        &self,
        entity: &str,
        radius_m: f64,
        rgba: [f64; 4],
    ) -> Result<(), RecordError> {
        self.rec
            .log_static(
                entity,
                &rerun::Ellipsoids3D::from_radii([radius_m as f32]).with_colors([color(rgba)]),
            )
            .map_err(|e| log_err(entity, e))
    }

    /// A static pose of an entity relative to its parent entity.
    pub fn log_pose_static(&self, entity: &str, pose: &Isometry3<f64>) -> Result<(), RecordError> {
        self.rec
            .log_static(
                entity,
                &rerun::Transform3D::from_translation(vec3f(&pose.translation.vector))
                    .with_quaternion(quatf(&pose.rotation)),
            )
            .map_err(|e| log_err(entity, e))
    }

    /// Poses of an entity over time (columnar), e.g. a body of the machine.
    pub fn log_poses(
        &self,
        entity: &str,
        times_s: &[f64],
        poses: &[Isometry3<f64>],
    ) -> Result<(), RecordError> {
        check_len(entity, times_s.len(), poses.len())?;
        let t: Vec<[f32; 3]> = poses.iter().map(|p| vec3f(&p.translation.vector)).collect();
        let q: Vec<rerun::Quaternion> = poses.iter().map(|p| quatf(&p.rotation)).collect();
        let cols = rerun::Transform3D::update_fields()
            .with_many_translation(t)
            .with_many_quaternion(q)
            .columns_of_unit_batches()
            .map_err(|e| log_err(entity, e))?;
        self.send_timed(entity, times_s, cols)
    }

    /// Columns on the `sim_time` timeline.
    fn send_timed(
        &self,
        entity: &str,
        times_s: &[f64],
        cols: impl IntoIterator<Item = rerun::SerializedComponentColumn>,
    ) -> Result<(), RecordError> {
        self.rec
            .send_columns(
                entity,
                [TimeColumn::new_duration_secs(
                    TIMELINE,
                    times_s.iter().copied(),
                )],
                cols,
            )
            .map_err(|e| log_err(entity, e))
    }

    /// A time series (columnar `Scalars`) with a display name.
    pub fn log_series(
        &self,
        entity: &str,
        name: &str,
        times_s: &[f64],
        values: &[f64],
    ) -> Result<(), RecordError> {
        check_len(entity, times_s.len(), values.len())?;
        self.rec
            .log_static(entity, &rerun::SeriesLines::new().with_names([name]))
            .map_err(|e| log_err(entity, e))?;
        let cols = rerun::Scalars::new(values.iter().copied())
            .columns_of_unit_batches()
            .map_err(|e| log_err(entity, e))?;
        self.send_timed(entity, times_s, cols)
    }

    /// Several time series sharing one time base as one entity: one row per time holding all
    /// the series' values, so the recording stores one time column (and one row id) for the
    /// group instead of one per series. `names` label the lines in the viewer.
    pub fn log_series_group(
        &self,
        entity: &str,
        names: &[&str],
        times_s: &[f64],
        series: &[&[f64]],
    ) -> Result<(), RecordError> {
        if names.len() != series.len() || series.is_empty() {
            return Err(RecordError::Log {
                entity: entity.to_string(),
                message: format!("{} names for {} series", names.len(), series.len()),
            });
        }
        for v in series {
            check_len(entity, times_s.len(), v.len())?;
        }
        self.rec
            .log_static(
                entity,
                &rerun::SeriesLines::new().with_names(names.iter().copied()),
            )
            .map_err(|e| log_err(entity, e))?;
        let width = series.len();
        let rows = (0..times_s.len()).flat_map(|k| series.iter().map(move |v| v[k]));
        let cols = rerun::Scalars::new(rows)
            .columns(std::iter::repeat_n(width, times_s.len()))
            .map_err(|e| log_err(entity, e))?;
        self.send_timed(entity, times_s, cols)
    }

    /// Send the layout the viewer opens on (see [`blueprint`]).
    pub fn send_blueprint(&self, protocol: blueprint::Protocol) -> Result<(), RecordError> {
        blueprint::send(&self.rec, protocol).map_err(|e| log_err("blueprint", e))
    }

    /// A spectrum (or any function of frequency) as a static bar chart with a frequency abscissa.
    pub fn log_spectrum(
        &self,
        entity: &str,
        freq_hz: &[f64],
        values: &[f64],
    ) -> Result<(), RecordError> {
        check_len(entity, freq_hz.len(), values.len())?;
        self.rec
            .log_static(
                entity,
                &rerun::BarChart::new(values.to_vec()).with_abscissa(freq_hz.to_vec()),
            )
            .map_err(|e| log_err(entity, e))
    }

    /// Bars at abscissae `x` (static bar chart), each `width` wide when given (grouped bars:
    /// several charts in one view side by side) and coloured `rgba` when given.
    pub fn log_bars(
        &self,
        entity: &str,
        x: &[f64],
        values: &[f64],
        width: Option<f64>,
        rgba: Option<[f64; 4]>,
    ) -> Result<(), RecordError> {
        check_len(entity, x.len(), values.len())?;
        let mut chart = rerun::BarChart::new(values.to_vec()).with_abscissa(x.to_vec());
        if let Some(w) = width {
            chart = chart.with_widths(vec![w as f32; x.len()]);
        }
        if let Some(c) = rgba {
            chart = chart.with_color(color(c));
        }
        self.rec
            .log_static(entity, &chart)
            .map_err(|e| log_err(entity, e))
    }

    /// A markdown document (static).
    pub fn log_markdown(&self, entity: &str, markdown: &str) -> Result<(), RecordError> {
        self.rec
            .log_static(entity, &rerun::TextDocument::from_markdown(markdown))
            .map_err(|e| log_err(entity, e))
    }

    fn close(self) -> Result<PathBuf, RecordError> {
        let err = |e: &dyn std::fmt::Display| RecordError::Finish {
            path: self.target.clone(),
            message: e.to_string(),
        };
        self.rec.flush_blocking().map_err(|e| err(&e))?;
        // Dropping the last handle closes the file sink.
        let Recorder {
            rec,
            partial,
            target,
        } = self;
        drop(rec);
        std::fs::rename(&partial, &target).map_err(|e| RecordError::Finish {
            path: target.clone(),
            message: e.to_string(),
        })?;
        Ok(target)
    }

    /// Flush and move the recording into place. Returns the final path.
    pub fn finish(self) -> Result<PathBuf, RecordError> {
        self.close()
    }

    /// Like [`Self::finish`] for an interrupted run: marks the recording incomplete in a
    /// markdown document `report/status` first.
    pub fn finish_incomplete(self, why: &str) -> Result<PathBuf, RecordError> {
        self.log_markdown("report/status", &format!("# Incomplete run\n\n{why}\n"))?;
        self.close()
    }
}
