//! The `hgmp` executable: the command line with the built-in allocators.

fn main() -> std::process::ExitCode {
    hgmp::main_with(hgmp::Registry::built_in())
}
