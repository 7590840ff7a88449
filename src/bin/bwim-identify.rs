//! `bwim-identify`: the identify stage process (see `bwim_stages::cli`).

// mimalloc: no lock between threads, flat memory over a day (bwim_stages::heap says why).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    bwim_stages::cli::identify_main()
}
