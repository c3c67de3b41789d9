//! naps-hypotheses (shell)
