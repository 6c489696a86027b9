//! The closed loop of [Paper] Algorithm 1. (Skeleton: filled by the integration work.)
