// Skeleton: replaced by the owner of this area.
fn main() {}
