//! FMI 2.0 co-simulation FMU of otm (issue 6). Not built yet: this crate is a placeholder member of the workspace.
