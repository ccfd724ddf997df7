pub mod directions;
pub mod hull;
pub mod random;
pub mod transfer;
pub mod visibility;
