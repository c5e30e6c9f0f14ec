
pub mod atomic;
pub mod figures;
