//! `[model]` (docs/spec.md 4.1).

use crate::error::SpecError;
use crate::spec::ModelSection;

use super::naming::{RESERVED_MODEL_NAMES, RESERVED_MODEL_TYPES, model_type_name};
use super::resolver::Resolver;

impl Resolver<'_> {
    /// The model name is an identifier, its UpperCamelCase (the generated model type) is no
    /// name the generated code uses, and it matches the file name.
    pub(super) fn model(&mut self, m: &ModelSection) -> Result<(), SpecError> {
        self.check_ident(&m.name, "model.name")?;
        self.model_type = model_type_name(m.name.get_ref());
        if RESERVED_MODEL_TYPES.contains(&self.model_type.as_str()) {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` would name the generated model type `{}`, which the generated code already uses; choose another name",
                    m.name.get_ref(),
                    self.model_type
                ),
            ));
        }
        if RESERVED_MODEL_NAMES.contains(&m.name.get_ref().as_str()) {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` is reserved: the generated module would clash with an item of the module that holds the models",
                    m.name.get_ref()
                ),
            ));
        }
        let stem = self.file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if !stem.is_empty() && stem != m.name.get_ref() {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` must match the file name `{stem}.toml`",
                    m.name.get_ref()
                ),
            ));
        }
        Ok(())
    }
}
