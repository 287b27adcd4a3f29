//! `aggregate-gen`: command-line front end (filled in below).
fn main() {}
