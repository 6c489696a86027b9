// Skeleton: the foundation work replaces this with bindgen on Debian's libmujoco-dev headers.
fn main() {}
