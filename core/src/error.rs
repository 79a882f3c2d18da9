//! The error type of the core: one enum per stage, composed with `#[from]`.

use thiserror::Error;

/// Any error of the core.
#[derive(Debug, Error)]
pub enum OtmError {
    #[error(transparent)]
    Lme(#[from] crate::lme::LmeError),
    #[error(transparent)]
    Material(#[from] crate::material::MaterialError),
}
