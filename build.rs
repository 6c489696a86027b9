//! Build script: bindgen on Debian's MuJoCo 2.2.2 headers (`libmujoco-dev`) and link `libmujoco`.
//!
//! The generated bindings land in `$OUT_DIR/mujoco_sys.rs` and are `include!`d by
//! `src/mujoco/sys.rs`. Every `mj*` function is imported as `extern "C-unwind"`
//! (`override_abi`), so that the Rust error handler installed in `mju_user_error` may panic and
//! unwind back through MuJoCo's frames to a `catch_unwind` in the wrapper (see
//! `src/mujoco/mod.rs`, "Errors never end the process").
//!
//! Missing headers or a missing libclang end the build with a message naming the Debian packages.
//!
//! It also lists the named experiments (`experiments/*.toml`) and the models (`models/*`) in
//! `$OUT_DIR/shipped.rs`, which the binary `include!`s: an installed binary (`cargo install
//! --path .`) carries them (`src/cli/shipped.rs`).

use std::env;
use std::path::{Path, PathBuf};

const INSTALL_HINT: &str =
    "install them with `sudo apt-get install -y libmujoco-dev libclang-dev` \
     (Debian/Ubuntu; MuJoCo 2.2.2 headers in /usr/include/mujoco, libclang for bindgen)";

fn fail(msg: &str) -> ! {
    // cargo shows build-script stderr on failure; a panic would add a backtrace hint, so print
    // the message plainly and exit non-zero.
    eprintln!("error: {msg}");
    println!("cargo::error={msg}");
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");

    let include_dir = env::var_os("MUJOCO_INCLUDE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/include"));
    let header = include_dir.join("mujoco/mujoco.h");
    if !header.is_file() {
        fail(&format!(
            "MuJoCo headers not found at {} (set MUJOCO_INCLUDE_DIR to the directory that holds \
             mujoco/mujoco.h, or {INSTALL_HINT})",
            header.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", header.display());

    if let Some(lib_dir) = env::var_os("MUJOCO_LIB_DIR") {
        println!(
            "cargo:rustc-link-search=native={}",
            Path::new(&lib_dir).display()
        );
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");

    if let Err(e) = clang_sys_present() {
        fail(&format!(
            "libclang is needed by bindgen but was not found ({e}); {INSTALL_HINT}"
        ));
    }

    // bindgen panics (rather than erring) when libclang cannot be loaded or crashes: catch that
    // too, so the user gets the install hint instead of a backtrace.
    let generated = std::panic::catch_unwind(|| {
        bindgen::Builder::default()
            .header(header.to_string_lossy())
            .clang_arg(format!("-I{}", include_dir.display()))
            .allowlist_function("mj.*")
            .allowlist_type("mj.*")
            .allowlist_var("mj.*")
            .override_abi(bindgen::Abi::CUnwind, "mj.*")
            .derive_default(true)
            .layout_tests(true)
            .generate_comments(false)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
            .generate()
    });
    let bindings = match generated {
        Ok(Ok(b)) => b,
        Err(_) => fail(&format!(
            "bindgen failed while loading or running libclang (message above); {INSTALL_HINT}"
        )),
        Ok(Err(e)) => fail(&format!(
            "bindgen could not process {}: {e}; check that libmujoco-dev (2.2.2) and libclang-dev \
             are installed: {INSTALL_HINT}",
            header.display()
        )),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("mujoco_sys.rs");
    if let Err(e) = bindings.write_to_file(&out) {
        fail(&format!("cannot write {}: {e}", out.display()));
    }
    ship_tree();
}

/// Writes `$OUT_DIR/shipped.rs`: `SHIPPED`, every file of `experiments/` and `models/` as
/// (path relative to the crate root, `include_bytes!` of it), sorted by path.
fn ship_tree() {
    let root =
        PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["experiments", "models"] {
        // A folder as a whole: a file added, removed or edited there reruns the script.
        println!("cargo:rerun-if-changed={dir}");
        let rd = match std::fs::read_dir(root.join(dir)) {
            Ok(rd) => rd,
            Err(e) => fail(&format!("cannot list {dir}/ to ship it in the binary: {e}")),
        };
        for e in rd.flatten() {
            let p = e.path();
            let keep = match dir {
                "experiments" => p.extension().is_some_and(|x| x == "toml"),
                _ => true,
            };
            if keep && p.is_file() {
                let name = e.file_name().to_string_lossy().into_owned();
                files.push((format!("{dir}/{name}"), p));
            }
        }
    }
    files.sort();
    let mut text = String::from(
        "/// The files the binary ships: (path relative to the tree, contents).\n\
         pub const SHIPPED: &[(&str, &[u8])] = &[\n",
    );
    for (rel, path) in &files {
        text.push_str(&format!(
            "    ({rel:?}, include_bytes!({:?})),\n",
            path.display().to_string()
        ));
    }
    text.push_str("];\n");
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("shipped.rs");
    if let Err(e) = std::fs::write(&out, text) {
        fail(&format!("cannot write {}: {e}", out.display()));
    }
}

/// bindgen (default `runtime` feature) loads libclang when `generate` runs and panics without a
/// useful hint if it is missing, so look for it first in the usual Debian places.
fn clang_sys_present() -> Result<(), String> {
    if env::var_os("LIBCLANG_PATH").is_some_and(|p| !p.is_empty()) {
        return Ok(());
    }
    let mut dirs: Vec<PathBuf> = [
        "/usr/lib/x86_64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib",
        "/usr/lib64",
        "/usr/local/lib",
    ]
    .iter()
    .map(PathBuf::from)
    .collect();
    if let Ok(rd) = std::fs::read_dir("/usr/lib") {
        for e in rd.flatten() {
            if e.file_name().to_string_lossy().starts_with("llvm-") {
                dirs.push(e.path().join("lib"));
            }
        }
    }
    let has_libclang = |d: &Path| {
        std::fs::read_dir(d)
            .map(|rd| {
                rd.flatten().any(|e| {
                    let n = e.file_name();
                    let n = n.to_string_lossy();
                    n.starts_with("libclang") && n.contains(".so")
                })
            })
            .unwrap_or(false)
    };
    if dirs.iter().any(|d| has_libclang(d)) {
        Ok(())
    } else {
        Err("no libclang*.so in the usual library directories and LIBCLANG_PATH is unset".into())
    }
}
