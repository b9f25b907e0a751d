fn main() {
    // No C runtime start files (`_start` is ours); libc only for memcpy
    // and friends, which core expects the platform to provide.
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
    println!("cargo:rustc-link-arg-bins=-lc");
}
