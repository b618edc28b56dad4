//! How a run of a robot or of a team ended (docs/semantics.md, "status"): its own file, because
//! both the runs and the claims they report name it.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The state stopped being finite; the run of this robot stopped there.
    Diverged,
    /// The robot left the free space of a sphere world (hit an obstacle or the boundary).
    Collided,
    /// The run broke the energy balance beyond
    /// [`ENERGY_TOLERANCE`](crate::balance::ENERGY_TOLERANCE): its numbers are not to be trusted
    /// at this dt. The run went on to t_end.
    Inaccurate,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Collided => "collided",
            Status::Inaccurate => "inaccurate",
        }
    }
}
