//! The manifest's own checks, I/O and lookups: its shape (variant ids, hashes), its content
//! digest, the hashes of the scenario and model files it names against the files as they are
//! now, reading / writing `manifest.json` (refused when hand-edited or stale), each variant's
//! scenario and its varied keys' values.
//!
//! May use: everything of [`super`] (the plan's types).

use super::*;

fn is_sha256(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

impl Manifest {
    /// What every manifest `plan` writes satisfies, checked before anything uses it (a digest
    /// can be recomputed by hand): variants, their ids `v0000…` in order (so that no id names
    /// a path outside `variants/`), hashes of 64 hex digits.
    fn check_shape(&self) -> Result<(), String> {
        if self.variants.is_empty() {
            return Err("no variants".into());
        }
        let width = (self.variants.len() - 1).to_string().len().max(4);
        for (k, v) in self.variants.iter().enumerate() {
            let expected = format!("v{k:0width$}");
            if v.id != expected {
                return Err(format!(
                    "variant {k} has id `{}`, expected `{expected}`",
                    v.id
                ));
            }
            if !is_sha256(&v.scenario_sha256) {
                return Err(format!(
                    "variant {}: scenario_sha256 is not a SHA-256",
                    v.id
                ));
            }
        }
        // A named design lists each variant's what-if: the same count and the same overrides.
        if let Design::Named { whatif } = &self.design {
            if whatif.len() != self.variants.len() {
                return Err(format!(
                    "{} named what-ifs for {} variants",
                    whatif.len(),
                    self.variants.len()
                ));
            }
            for (w, v) in whatif.iter().zip(&self.variants) {
                if !v.overrides.starts_with(&w.overrides) {
                    return Err(format!(
                        "variant {}: its overrides are not those of what-if `{}`",
                        v.id, w.name
                    ));
                }
            }
        }
        for h in [
            &self.digest,
            &self.scenario.sha256,
            &self.scenario.model_sha256,
        ] {
            if !is_sha256(h) {
                return Err(format!("`{h}` is not a SHA-256"));
            }
        }
        Ok(())
    }

    /// SHA-256 of the manifest's JSON with `digest` empty.
    pub fn content_digest(&self) -> String {
        let unsealed = Manifest {
            digest: String::new(),
            ..self.clone()
        };
        let json = serde_json::to_vec(&unsealed).expect("a manifest serialises");
        sha256_hex(&json)
    }

    /// Write `manifest.json` into `dir` (created), atomically.
    pub fn save(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        crate::report::write_json(&dir.join(MANIFEST_FILE), self)?;
        Ok(())
    }

    /// Read and verify `dir/manifest.json`: the format, the digest, the variants' ids.
    pub fn load(dir: &Path) -> Result<Self, StudyError> {
        let path = dir.join(MANIFEST_FILE);
        let text = read_text(&path, Limit::JsonBytes, "study manifest")?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| StudyError::Manifest {
            path: path.clone(),
            problem: format!("not a study manifest: {e}"),
        })?;
        let bad = |problem: String| StudyError::Manifest {
            path: path.clone(),
            problem,
        };
        if m.format != FORMAT {
            return Err(bad(format!("format `{}`, expected `{FORMAT}`", m.format)));
        }
        m.check_shape().map_err(bad)?;
        let digest = m.content_digest();
        if digest != m.digest {
            return Err(bad(format!(
                "its content does not match its digest (edited by hand?): digest {}, content {digest}; plan the study again",
                m.digest
            )));
        }
        Ok(m)
    }

    /// Refuse a manifest whose scenario or model changed since the plan, or planned by another
    /// deltatwin version.
    pub fn check_inputs(&self) -> Result<LoadedScenario, StudyError> {
        if self.deltatwin_version != env!("CARGO_PKG_VERSION") {
            return Err(StudyError::Version {
                what: "the manifest".into(),
                found: self.deltatwin_version.clone(),
            });
        }
        let base = Scenario::load(&self.scenario.path)?;
        let now = scenario_ref(&base)?;
        for (what, planned, found) in [
            ("scenario file", &self.scenario.sha256, &now.sha256),
            (
                "model files",
                &self.scenario.model_sha256,
                &now.model_sha256,
            ),
        ] {
            if planned != found {
                return Err(StudyError::InputChanged {
                    path: self.scenario.path.clone(),
                    what,
                    planned: planned.clone(),
                    found: found.clone(),
                });
            }
        }
        Ok(base)
    }

    /// The variant's scenario, rebuilt from the base and checked against its planned hash.
    pub fn variant_scenario(
        &self,
        base: &LoadedScenario,
        k: usize,
    ) -> Result<LoadedScenario, StudyError> {
        let v = &self.variants[k];
        let (sc, text) = variation::apply(base, &v.overrides)?;
        let found = sha256_hex(text.as_bytes());
        if found != v.scenario_sha256 {
            return Err(StudyError::VariantChanged {
                id: v.id.clone(),
                planned: v.scenario_sha256.clone(),
                found,
            });
        }
        check_settings(sc, self.settings)
    }

    /// The keys the variants differ by, in the design's order.
    pub fn keys(&self) -> Vec<String> {
        match &self.design {
            Design::Grid { vary } => vary.iter().map(|v| v.key.clone()).collect(),
            Design::Sampled { spread, .. } => spread.iter().map(|s| s.key.clone()).collect(),
            Design::Named { .. } => vec![WHATIF_KEY.to_string()],
        }
    }

    /// The value of [`Manifest::keys`]' key `key` for variant `k`: the override's value, or a
    /// named design's what-if name; empty where the variant does not set it.
    pub fn key_value(&self, k: usize, key: &str) -> String {
        if let (Design::Named { whatif }, WHATIF_KEY) = (&self.design, key) {
            return whatif.get(k).map_or(String::new(), |w| w.name.clone());
        }
        self.variants[k]
            .overrides
            .iter()
            .find(|o| o.key == key)
            .map_or(String::new(), |o| o.value.clone())
    }
}
