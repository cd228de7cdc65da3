//! The domain's vocabulary in plain types: what a render, a bench and the
//! viewer are asked to do (`RenderJob`, `BenchJob`, `Settings`) and every
//! option they choose among (`options`). The command line (`cli/`) maps
//! its arguments onto these; nothing here knows of clap, and the renderer,
//! the passes, the bench and the viewer know only these.
pub mod job;
pub mod options;
pub mod settings;

pub use job::{BenchJob, Exposure, GpuRequest, RenderJob, RenderParser, ViewJob};
pub use options::*;
pub use settings::Settings;

/// An option with a fixed set of named values (`--technique rsm`): the
/// names are what the command line, timings.json and the bench's files
/// say; `help` is each value's one-line description for `--help`.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every value, in the order `--help` lists them.
    const ALL: &'static [Self];
    fn name(self) -> &'static str;
    /// The first paragraph of the value's doc comment, on one line, without
    /// its final period (None for an undocumented value).
    fn help(self) -> Option<String>;
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }
}

/// A value's doc-comment lines as one line of help: the first paragraph,
/// lines joined by spaces, without a final period.
pub fn doc_help(lines: &[&str]) -> Option<String> {
    let first: Vec<&str> = lines.iter().map(|l| l.trim()).take_while(|l| !l.is_empty()).collect();
    if first.is_empty() {
        return None;
    }
    let joined = first.join(" ");
    Some(joined.strip_suffix('.').unwrap_or(&joined).to_string())
}

/// Defines a `Choice` enum: each variant with its doc comment (its help)
/// and its name, serialised as that name.
macro_rules! choice {
    ($(#[$meta:meta])* pub enum $ty:ident { $($(#[doc = $doc:literal])* $variant:ident = $name:literal,)+ }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $ty {
            $($(#[doc = $doc])* $variant,)+
        }

        impl $crate::domain::Choice for $ty {
            const ALL: &'static [Self] = &[$($ty::$variant),+];
            fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }
            fn help(self) -> Option<String> {
                match self {
                    $($ty::$variant => $crate::domain::doc_help(&[$($doc),*]),)+
                }
            }
        }

        impl $ty {
            /// The value's name, as the command line and the outputs say it.
            pub fn name(self) -> &'static str {
                $crate::domain::Choice::name(self)
            }
        }

        impl serde::Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
                let name = <std::borrow::Cow<'de, str>>::deserialize(d)?;
                <Self as $crate::domain::Choice>::from_name(&name).ok_or_else(|| {
                    let names: Vec<&str> = <Self as $crate::domain::Choice>::ALL.iter().map(|c| c.name()).collect();
                    serde::de::Error::custom(format!("unknown {} '{name}' (one of {})", stringify!($ty), names.join(", ")))
                })
            }
        }
    };
}
pub(crate) use choice;
