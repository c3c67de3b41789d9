//! naps-experiment (shell)
