//! The what-ifs users bring (thesis 3.1.3 and 2.3; issue 14 item 5): named sets of machine
//! overrides — stiffer rails, the 2.4 kg composite platform, the bolted base, lighter links, a
//! stiffer screw — that a mode table (`deltatwin modal --compare`), a study
//! (`deltatwin study FILE --whatif …`) and the side-by-side report (`deltatwin whatif`) all read
//! from one table, [`PRESETS`].
//!
//! Owns: the presets (name, what the thesis says they set, the scenario keys they set) and the
//! parsing of a what-if list (`baseline,rails2,light-platform+rails2`). May use
//! [`crate::scenario`] (the overrides' type) and toml.

use super::StudyError;
use super::variation::Override;
use crate::scenario::Overrides;

/// The scenario table the presets' keys live in.
pub const OVERRIDES_PREFIX: &str = "machine.overrides.";

/// A named what-if: its name, what it sets (thesis words), the `machine.overrides` keys it sets
/// and their TOML values, and whether only the compliant machine has what it changes (the rigid
/// design model has no rails, screws, feet or link springs: the runner refuses those keys on it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    pub name: &'static str,
    pub sets: &'static str,
    pub overrides: &'static [(&'static str, &'static str)],
    pub compliant_only: bool,
}

/// The presets; `baseline` (the model file as it is) first.
pub const PRESETS: [Preset; 6] = [
    Preset {
        name: "baseline",
        sets: "the model file as it is",
        overrides: &[],
        compliant_only: false,
    },
    Preset {
        name: "anchored",
        sets: "base bolted to the ground",
        overrides: &[("anchored_base", "true")],
        compliant_only: true,
    },
    Preset {
        name: "light-platform",
        sets: "2.4 kg composite sandwich platform (replaces platform + wedges, 16.8 kg)",
        overrides: &[("platform_mass_kg", "2.4")],
        compliant_only: false,
    },
    Preset {
        name: "rails2",
        sets: "rail vertex stiffness × 2",
        overrides: &[("rail_stiffness_factor", "2.0")],
        compliant_only: true,
    },
    Preset {
        name: "screw2",
        sets: "ball-screw axial stiffness × 2",
        overrides: &[("screw_stiffness_factor", "2.0")],
        compliant_only: true,
    },
    Preset {
        name: "light-links",
        sets: "links and cardan crosses at half mass (assumption: the thesis gives no figure)",
        overrides: &[("link_mass_factor", "0.5")],
        compliant_only: true,
    },
];

/// One what-if of a list: its name as given and the presets it joins (indices into
/// [`PRESETS`], sorted, each once).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WhatIf {
    pub name: String,
    pub parts: Vec<usize>,
}

impl WhatIf {
    /// The presets' names, in [`PRESETS`] order.
    pub fn part_names(&self) -> Vec<&'static str> {
        self.parts.iter().map(|&p| PRESETS[p].name).collect()
    }

    /// What it sets, thesis words, one entry per preset.
    pub fn sets(&self) -> Vec<&'static str> {
        self.parts.iter().map(|&p| PRESETS[p].sets).collect()
    }

    /// The presets it joins that only the compliant machine has.
    pub fn compliant_only(&self) -> Vec<&'static str> {
        self.parts
            .iter()
            .filter(|&&p| PRESETS[p].compliant_only)
            .map(|&p| PRESETS[p].name)
            .collect()
    }

    /// Its scenario-file keys and values (`machine.overrides.K = V`).
    pub fn overrides(&self) -> Vec<Override> {
        self.parts
            .iter()
            .flat_map(|&p| PRESETS[p].overrides)
            .map(|(k, v)| Override {
                key: format!("{OVERRIDES_PREFIX}{k}"),
                value: (*v).to_string(),
            })
            .collect()
    }

    /// The same keys read as the scenario's `[machine.overrides]` table, the type the twin's
    /// builder takes: one source for both paths.
    pub fn machine_overrides(&self) -> Overrides {
        let text: String = self
            .parts
            .iter()
            .flat_map(|&p| PRESETS[p].overrides)
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect();
        // The presets are constants of this file, checked by a test: they always parse.
        toml::from_str(&text).expect("the presets are valid `[machine.overrides]` keys")
    }
}

/// Parse a what-if list: comma-separated items, each a `+`-joined set of preset names; at least
/// `min_items` items, each name known, no item twice.
pub fn parse_list(list: &str, min_items: usize) -> Result<Vec<WhatIf>, StudyError> {
    let known = || {
        PRESETS
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out: Vec<WhatIf> = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let mut parts = Vec::new();
        for p in item.split('+').map(str::trim) {
            let Some(i) = PRESETS.iter().position(|k| k.name == p) else {
                return Err(StudyError::WhatIfName {
                    name: p.to_string(),
                    item: item.to_string(),
                    known: known(),
                });
            };
            parts.push(i);
        }
        parts.sort_unstable();
        parts.dedup();
        // `baseline` sets nothing: joined with others it is those others.
        if parts.len() > 1 {
            parts.retain(|&p| !PRESETS[p].overrides.is_empty());
        }
        if out.iter().any(|w| w.parts == parts) {
            return Err(StudyError::WhatIfTwice {
                item: item.to_string(),
            });
        }
        out.push(WhatIf {
            name: item.to_string(),
            parts,
        });
    }
    if out.len() < min_items {
        return Err(StudyError::WhatIfCount {
            list: list.to_string(),
            found: out.len(),
            expected: min_items,
        });
    }
    Ok(out)
}
