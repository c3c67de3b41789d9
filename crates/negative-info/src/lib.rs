//! naps-negative-info (shell)
