//! The controllers a run can use, by name: one dispatch (the enum below, as tokenizers'
//! `ModelWrapper`), and the names exported once to the binding and from there to Python.
//! A pack builds only the law of its controller (run.rs) and evaluates it through
//! `drive::Law`.

/// Which controller drives the robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    /// The passivity-based switching law (6) with its supervisor.
    Switching,
    /// The baseline: the polar posture law with an inner velocity loop (baseline.rs).
    Polar,
}

impl Controller {
    /// Every controller, in the order their names are listed.
    pub const ALL: [Controller; 2] = [Controller::Switching, Controller::Polar];

    pub fn name(self) -> &'static str {
        match self {
            Controller::Switching => "switching",
            Controller::Polar => "polar",
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the supervisor switches sigma under this controller (the baseline has no sigma).
    pub fn supervised(self) -> bool {
        match self {
            Controller::Switching => true,
            Controller::Polar => false,
        }
    }

    /// The names of [`Controller::ALL`].
    pub fn names() -> Vec<&'static str> {
        Self::ALL.map(Self::name).to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_to_its_controller() {
        for c in Controller::ALL {
            assert_eq!(Controller::parse(c.name()), Some(c));
        }
        assert_eq!(Controller::parse("pid"), None);
    }
}
