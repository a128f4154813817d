//! No command writes over one of its inputs or into a suite it reads.
//!
//! A command lists what it reads ([`Guard::input`]), the suite folders nothing may be written
//! into ([`Guard::suite`]) and what it will write ([`Guard::output`] for a file,
//! [`Guard::output_folder`] for a folder it fills); [`Guard::check`], called before any work
//! starts, refuses the first clash in one line naming both sides. Two paths are the same file
//! when they resolve to the same place (symbolic links and `..` followed, a missing file
//! resolved through its nearest existing folder) or, for existing files, name the same inode
//! (device and inode number: hard links).

use std::path::{Path, PathBuf};

use crate::scene::{AmbientDesc, MeshSource, SceneDesc};

/// An output that would destroy an input, another output or a suite.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{output_role} {}: would write over {what} {input_role} ({}); choose another {}", output.display(), input.display(), if *folder { "folder" } else { "file" })]
pub struct Clash {
    /// The output's flag (`--diff`, `--out`, ...).
    pub output_role: String,
    /// The output as given.
    pub output: PathBuf,
    /// What it clashes with: `"the input"`, `"the output"`, `"the suite"`, ...
    pub what: &'static str,
    /// That side's role (`A`, `--env`, `SUITE`, ...).
    pub input_role: String,
    /// That side's path as given.
    pub input: PathBuf,
    /// Whether the output is a folder.
    pub folder: bool,
}

/// One path and what it is for, resolved once.
#[derive(Clone, Debug)]
struct Entry {
    role: String,
    path: PathBuf,
    resolved: PathBuf,
    inode: Option<(u64, u64)>,
    /// An existing folder (an environment given as six face images).
    folder: bool,
}

impl Entry {
    fn new(role: &str, path: &Path) -> Entry {
        Entry {
            role: role.to_string(),
            path: path.to_owned(),
            resolved: resolve(path),
            inode: inode(path),
            folder: path.is_dir(),
        }
    }

    /// The same file: the same resolved path or the same inode.
    fn same(&self, other: &Entry) -> bool {
        self.resolved == other.resolved || (self.inode.is_some() && self.inode == other.inode)
    }

    /// Whether writing `self` would replace `input` or a file inside it (an input folder).
    fn overwrites(&self, input: &Entry) -> bool {
        self.same(input) || (input.folder && inside(&self.resolved, &input.resolved))
    }
}

/// The inputs, suites and outputs of one command.
#[derive(Clone, Debug, Default)]
pub struct Guard {
    inputs: Vec<Entry>,
    suites: Vec<Entry>,
    outputs: Vec<Entry>,
    folders: Vec<Entry>,
}

/// The outputs of the whole process rather than of one command ([`add_process_output`]).
static PROCESS_OUTPUTS: std::sync::Mutex<Vec<(String, PathBuf)>> =
    std::sync::Mutex::new(Vec::new());

/// Declares an output of the whole process, not of one command (the command line's
/// `--trace FILE`): every [`Guard`] made afterwards checks it like its own outputs.
pub fn add_process_output(flag: &str, path: &Path) {
    let mut list = PROCESS_OUTPUTS.lock().unwrap_or_else(|p| p.into_inner());
    list.push((flag.to_string(), path.to_owned()));
}

impl Guard {
    /// No paths yet but the process's own outputs ([`add_process_output`]).
    pub fn new() -> Guard {
        let list = PROCESS_OUTPUTS.lock().unwrap_or_else(|p| p.into_inner());
        list.iter()
            .fold(Guard::default(), |g, (flag, path)| g.output(flag, path))
    }

    /// A file (or folder) the command reads, named `role` in messages (`A`, `--env`).
    pub fn input(mut self, role: &str, path: &Path) -> Guard {
        self.inputs.push(Entry::new(role, path));
        self
    }

    /// A folder the command reads as a suite: nothing may be written into it, nor may an
    /// output folder hold it.
    pub fn suite(mut self, role: &str, folder: &Path) -> Guard {
        self.suites.push(Entry::new(role, folder));
        self
    }

    /// A scene file and every file it names (glTF meshes, environments, cost tables).
    pub fn scene(mut self, desc: &SceneDesc) -> Guard {
        let file = desc.file.display().to_string();
        self = self.input("SCENE", &desc.file);
        for o in &desc.objects {
            if let MeshSource::Gltf(path) = &o.mesh {
                self = self.input(&format!("mesh of {file}"), &desc.base_dir.join(path));
            }
        }
        let (env, costs) = match &desc.ambient {
            AmbientDesc::Cubemap { environment, .. } | AmbientDesc::Fitted { environment, .. } => {
                (Some(environment), None)
            }
            AmbientDesc::Auto {
                environment, costs, ..
            } => (Some(environment), costs.as_ref()),
            _ => (None, None),
        };
        if let Some(e) = env {
            self = self.input(&format!("environment of {file}"), &desc.base_dir.join(e));
        }
        if let Some(c) = costs {
            self = self.input(&format!("costs of {file}"), &desc.base_dir.join(c));
        }
        self
    }

    /// [`Guard::scene`] when a scene is given (commands whose scene is optional).
    pub fn scene_opt(self, desc: Option<&SceneDesc>) -> Guard {
        match desc {
            Some(d) => self.scene(d),
            None => self,
        }
    }

    /// [`Guard::output`] when `path` is given.
    pub fn output_opt(self, flag: &str, path: Option<&Path>) -> Guard {
        match path {
            Some(p) => self.output(flag, p),
            None => self,
        }
    }

    /// A file the command writes, named by its flag.
    pub fn output(mut self, flag: &str, path: &Path) -> Guard {
        self.outputs.push(Entry::new(flag, path));
        self
    }

    /// A folder the command fills (a report, a study): no input may lie inside it.
    pub fn output_folder(mut self, flag: &str, folder: &Path) -> Guard {
        self.folders.push(Entry::new(flag, folder));
        self
    }

    /// [`Guard::output_folder`] when `folder` is given.
    pub fn output_folder_opt(self, flag: &str, folder: Option<&Path>) -> Guard {
        match folder {
            Some(f) => self.output_folder(flag, f),
            None => self,
        }
    }

    /// The first clash: an output that is an input, another output, or inside a suite; an
    /// output folder that holds an input, a suite or another output, or lies inside a suite.
    pub fn check(&self) -> Result<(), Clash> {
        let clash = |o: &Entry, what, i: &Entry, folder| Clash {
            output_role: o.role.clone(),
            output: o.path.clone(),
            what,
            input_role: i.role.clone(),
            input: i.path.clone(),
            folder,
        };
        for (k, o) in self.outputs.iter().enumerate() {
            if let Some(i) = self.inputs.iter().find(|i| o.overwrites(i)) {
                return Err(clash(o, "the input", i, false));
            }
            if let Some(s) = self
                .suites
                .iter()
                .find(|s| inside(&o.resolved, &s.resolved))
            {
                return Err(clash(o, "the suite", s, false));
            }
            if let Some(p) = self.outputs[..k].iter().find(|p| o.same(p)) {
                return Err(clash(o, "the output", p, false));
            }
        }
        for (k, f) in self.folders.iter().enumerate() {
            if let Some(s) = self
                .suites
                .iter()
                .find(|s| inside(&f.resolved, &s.resolved) || inside(&s.resolved, &f.resolved))
            {
                return Err(clash(f, "the suite", s, true));
            }
            if let Some(i) = self
                .inputs
                .iter()
                .find(|i| inside(&i.resolved, &f.resolved))
            {
                return Err(clash(f, "the input", i, true));
            }
            let others = self.outputs.iter().chain(&self.folders[..k]);
            if let Some(o) = others
                .into_iter()
                .find(|o| inside(&o.resolved, &f.resolved) || inside(&f.resolved, &o.resolved))
            {
                return Err(clash(f, "the output", o, true));
            }
        }
        Ok(())
    }
}

/// Whether `path` is `folder` or lies inside it (both resolved).
fn inside(path: &Path, folder: &Path) -> bool {
    path.starts_with(folder)
}

/// `path` made absolute with symbolic links and `..` resolved: canonical when it exists,
/// else its nearest existing ancestor's canonical form with the rest appended.
pub fn resolve(path: &Path) -> PathBuf {
    if let Ok(c) = path.canonicalize() {
        return c;
    }
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(mut c) = cur.canonicalize() {
            c.extend(rest.iter().rev());
            return c;
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                cur = parent;
            }
            _ => return abs,
        }
    }
}

/// Device and inode number of an existing file.
#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Device and inode number of an existing file (not known off Unix: paths only).
#[cfg(not(unix))]
fn inode(_path: &Path) -> Option<(u64, u64)> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> crate::testdata::Scratch {
        crate::testdata::Scratch::new(&format!("guard-{name}"))
    }

    #[test]
    fn an_output_over_an_input_is_refused_by_path_link_or_inode() {
        let d = temp_dir("files");
        let a = d.join("a.png");
        std::fs::write(&a, b"x").unwrap();
        // The same path spelled another way, through `..`.
        let again = d.join("sub").join("..").join("a.png");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let e = Guard::new()
            .input("A", &a)
            .output("--diff", &again)
            .check()
            .unwrap_err();
        assert_eq!(e.what, "the input");
        assert!(e.to_string().starts_with("--diff "), "{e}");
        assert!(
            e.to_string().contains(": would write over the input A ("),
            "{e}"
        );
        // A hard link: another name, the same inode.
        let hard = d.join("hard.png");
        std::fs::hard_link(&a, &hard).unwrap();
        assert!(Guard::new()
            .input("A", &a)
            .output("--out", &hard)
            .check()
            .is_err());
        // A symbolic link to the input.
        #[cfg(unix)]
        {
            let soft = d.join("soft.png");
            std::os::unix::fs::symlink(&a, &soft).unwrap();
            assert!(Guard::new()
                .input("A", &a)
                .output("--out", &soft)
                .check()
                .is_err());
        }
        // A file inside an input folder (six cube faces) would replace one of its faces.
        let faces = d.join("faces");
        std::fs::create_dir_all(&faces).unwrap();
        let e = Guard::new()
            .input("--env", &faces)
            .output("--out", &faces.join("px.png"))
            .check()
            .unwrap_err();
        assert_eq!(e.input_role, "--env");
        // Another file is fine, existing or not, in a folder that does not exist yet.
        let ok = Guard::new()
            .input("A", &a)
            .output("--diff", &d.join("new").join("diff.png"))
            .check();
        assert_eq!(ok, Ok(()));
    }

    #[test]
    fn outputs_may_not_meet_each_other_or_a_suite() {
        let d = temp_dir("suite");
        let suite = d.join("suite");
        std::fs::create_dir_all(&suite).unwrap();
        let e = Guard::new()
            .output("--out", &d.join("x.png"))
            .output("--exr", &d.join("x.png"))
            .check()
            .unwrap_err();
        assert_eq!((e.what, e.input_role.as_str()), ("the output", "--out"));
        let e = Guard::new()
            .suite("SUITE", &suite)
            .output("--json", &suite.join("deep").join("m.json"))
            .check()
            .unwrap_err();
        assert_eq!(e.what, "the suite");
        // A report folder that is the suite, inside it, or holds it.
        for dir in [suite.clone(), suite.join("report"), d.clone()] {
            let e = Guard::new()
                .suite("SUITE", &suite)
                .output_folder("--report", &dir)
                .check()
                .unwrap_err();
            assert!(e.folder, "{e}");
            assert!(e.to_string().ends_with("choose another folder"), "{e}");
        }
        // A folder holding an input, or an output file inside an output folder.
        let scene = d.join("scenes").join("a.toml");
        assert!(Guard::new()
            .input("SCENE", &scene)
            .output_folder("--out", &d.join("scenes"))
            .check()
            .is_err());
        assert!(Guard::new()
            .output("--json", &d.join("study").join("study.json"))
            .output_folder("--out", &d.join("study"))
            .check()
            .is_err());
        assert_eq!(
            Guard::new()
                .suite("SUITE", &suite)
                .output_folder("--report", &d.join("report"))
                .output("--junit", &d.join("junit.xml"))
                .check(),
            Ok(())
        );
    }
}
