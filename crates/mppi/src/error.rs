//! Planner errors. A planning call that fails still returns a safe command (see [`crate::Plan`]).

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("planner config: `{key}` {message}")]
    Config { key: String, message: String },
    #[error("vessel {agent}: non-finite state {state:?}")]
    NonFiniteState { agent: u32, state: [f64; 6] },
    #[error("vessel {agent}: non-finite local goal")]
    NonFiniteGoal { agent: u32 },
    #[error("no sampled input sequence had a finite cost")]
    NoFiniteSample,
    #[error("the planned system is empty")]
    NoAgents,
    /// A goal estimator's predictor could not forecast a neighbour: an error of the episode, not
    /// a neighbour silently assumed at rest.
    #[error(
        "vessel {agent}: the `{predictor}` predictor could not forecast vessel {other}: {message}"
    )]
    Forecast {
        agent: u32,
        other: u32,
        predictor: String,
        message: String,
    },
}
