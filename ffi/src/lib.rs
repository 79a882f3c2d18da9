//! C-ABI library of otm (issue 5). Not built yet: this crate is a placeholder member of the workspace.
