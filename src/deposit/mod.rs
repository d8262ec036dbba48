//! Deposition engine (SPEC §2–3, paper Sec. II C): discs placed one at a time in the
//! shuffled order of a size distribution, by the random or the potential-based protocol,
//! in a box periodic in x with a flat floor. The engine is a stream: [`Deposition`] yields
//! each [`Particle`](crate::geometry::Particle) the moment it is placed, so `pack`, the node
//! and the sweep all consume the same sequence.
