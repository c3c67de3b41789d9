//! naps-scenario (shell)
