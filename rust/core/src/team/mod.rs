//! Teams of robots (Sec. V): coordination under the control (16) with a centralized supervisor.
