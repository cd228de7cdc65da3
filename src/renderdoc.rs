//! RenderDoc's in-app API (renderdoc_app.h, API 1.6.0): loads
//! librenderdoc.so before the Vulkan instance exists, so that its layer
//! hooks the instance, and captures chosen frames with Start/EndFrameCapture
//! on the instance's device pointer and no window — headless renders are
//! captured as well as the viewer's. Under `renderdoccmd capture` the library
//! is already loaded and the same calls are used.
use crate::{Error, Result};
use ash::vk::Handle;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};

/// eRENDERDOC_API_Version_1_6_0.
const API_VERSION_1_6_0: c_int = 10600;

/// Where the library is looked for (Debian installs it in /usr/lib, which
/// the dynamic loader searches); `VPLAB_RENDERDOC_LIB` overrides it.
const LIBRARY: &str = "librenderdoc.so";

type GetApi = unsafe extern "C" fn(version: c_int, out: *mut *mut c_void) -> c_int;
type Fn0 = unsafe extern "C" fn();
type StartFrameCapture = unsafe extern "C" fn(device: *mut c_void, window: *mut c_void);
type EndFrameCapture = unsafe extern "C" fn(device: *mut c_void, window: *mut c_void) -> u32;
type SetPathTemplate = unsafe extern "C" fn(template: *const c_char);
type GetNumCaptures = unsafe extern "C" fn() -> u32;
type GetCapture = unsafe extern "C" fn(index: u32, path: *mut c_char, length: *mut u32, timestamp: *mut u64) -> u32;
type GetApiVersion = unsafe extern "C" fn(major: *mut c_int, minor: *mut c_int, patch: *mut c_int);
type SetCaptureTitle = unsafe extern "C" fn(title: *const c_char);

/// RENDERDOC_API_1_6_0: the function table, member for member in the
/// header's order (unions are one pointer; members vplab never calls are
/// typed as `Fn0` placeholders that keep the offsets).
#[repr(C)]
struct Api {
    get_api_version: GetApiVersion,
    _set_capture_option_u32: Fn0,
    _set_capture_option_f32: Fn0,
    _get_capture_option_u32: Fn0,
    _get_capture_option_f32: Fn0,
    _set_focus_toggle_keys: Fn0,
    _set_capture_keys: Fn0,
    _get_overlay_bits: Fn0,
    _mask_overlay_bits: Fn0,
    _remove_hooks: Fn0,
    _unload_crash_handler: Fn0,
    set_capture_file_path_template: SetPathTemplate,
    _get_capture_file_path_template: Fn0,
    get_num_captures: GetNumCaptures,
    get_capture: GetCapture,
    _trigger_capture: Fn0,
    _is_target_control_connected: Fn0,
    _launch_replay_ui: Fn0,
    _set_active_window: Fn0,
    start_frame_capture: StartFrameCapture,
    _is_frame_capturing: Fn0,
    end_frame_capture: EndFrameCapture,
    _trigger_multi_frame_capture: Fn0,
    _set_capture_file_comments: Fn0,
    _discard_frame_capture: Fn0,
    _show_replay_ui: Fn0,
    set_capture_title: SetCaptureTitle,
}

/// `Api`'s members in order, as renderdoc_app.h names them (a union by its
/// last member); a test checks them against the installed header.
pub const API_MEMBERS: [&str; 27] = [
    "GetAPIVersion",
    "SetCaptureOptionU32",
    "SetCaptureOptionF32",
    "GetCaptureOptionU32",
    "GetCaptureOptionF32",
    "SetFocusToggleKeys",
    "SetCaptureKeys",
    "GetOverlayBits",
    "MaskOverlayBits",
    "RemoveHooks",
    "UnloadCrashHandler",
    "SetCaptureFilePathTemplate",
    "GetCaptureFilePathTemplate",
    "GetNumCaptures",
    "GetCapture",
    "TriggerCapture",
    "IsTargetControlConnected",
    "LaunchReplayUI",
    "SetActiveWindow",
    "StartFrameCapture",
    "IsFrameCapturing",
    "EndFrameCapture",
    "TriggerMultiFrameCapture",
    "SetCaptureFileComments",
    "DiscardFrameCapture",
    "ShowReplayUI",
    "SetCaptureTitle",
];

/// The loaded library and its API table.
pub struct RenderDoc {
    /// Never closed (ManuallyDrop): RenderDoc's hooks and its threads live
    /// in the library for the rest of the process.
    _library: std::mem::ManuallyDrop<libloading::Library>,
    api: &'static Api,
    pub version: (i32, i32, i32),
    pub library: String,
}

// SAFETY: the API table is immutable and RenderDoc's entry points are
// thread-safe; vplab calls them from one thread at a time anyway.
unsafe impl Send for RenderDoc {}
unsafe impl Sync for RenderDoc {}

impl RenderDoc {
    /// Loads librenderdoc.so (or finds it already loaded by `renderdoccmd
    /// capture`) and gets its API. Call before creating the Vulkan instance.
    pub fn load() -> Result<RenderDoc> {
        let library = std::env::var("VPLAB_RENDERDOC_LIB").unwrap_or_else(|_| LIBRARY.to_string());
        let missing = |why: String| {
            Error::Unsupported(format!(
                "--renderdoc-capture needs RenderDoc, and {library} could not be loaded ({why}); install it (Debian: apt-get install librenderdoc renderdoccmd) or run under `renderdoccmd capture`"
            ))
        };
        // SAFETY: loading RenderDoc runs its initialisers, which install its
        // hooks; it is built to be loaded into applications this way.
        let lib = unsafe { libloading::Library::new(&library) }.map_err(|e| missing(e.to_string()))?;
        // SAFETY: RENDERDOC_GetAPI has this signature in every API version.
        let get_api: libloading::Symbol<GetApi> =
            unsafe { lib.get(b"RENDERDOC_GetAPI\0") }.map_err(|e| missing(format!("no RENDERDOC_GetAPI: {e}")))?;
        let mut table: *mut c_void = std::ptr::null_mut();
        // SAFETY: RenderDoc writes a pointer to its static API table.
        let ok = unsafe { get_api(API_VERSION_1_6_0, &mut table) };
        if ok != 1 || table.is_null() {
            return Err(missing("it does not offer API 1.6.0 (RenderDoc 1.24 or newer does)".into()));
        }
        // SAFETY: for version 1.6.0 the table is a RENDERDOC_API_1_6_0, which
        // `Api` mirrors; it lives as long as the library, which we never unload.
        let api: &'static Api = unsafe { &*(table as *const Api) };
        let (mut major, mut minor, mut patch) = (0, 0, 0);
        // SAFETY: writes three ints.
        unsafe { (api.get_api_version)(&mut major, &mut minor, &mut patch) };
        Ok(RenderDoc { _library: std::mem::ManuallyDrop::new(lib), api, version: (major, minor, patch), library })
    }

    /// Where captures go: RenderDoc appends `_frameN.rdc` (or
    /// `_capture.rdc`) to the template.
    pub fn set_path_template(&self, template: &Path) -> Result<()> {
        if let Some(dir) = template.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| Error::Write { path: dir.to_path_buf(), source })?;
        }
        let c = CString::new(template.to_string_lossy().as_bytes())
            .map_err(|_| Error::arg("--renderdoc-out", "the path holds a NUL byte"))?;
        // SAFETY: RenderDoc copies the string.
        unsafe { (self.api.set_capture_file_path_template)(c.as_ptr()) };
        Ok(())
    }

    /// Starts capturing everything submitted on `instance`'s devices.
    pub fn start(&self, instance: &ash::Instance, title: &str) {
        let device = device_pointer(instance);
        let title = CString::new(title).unwrap_or_default();
        // SAFETY: the device pointer is the instance's dispatch table, as
        // RENDERDOC_DEVICEPOINTER_FROM_VKINSTANCE defines it; a null window
        // captures without a swapchain.
        unsafe {
            (self.api.start_frame_capture)(device, std::ptr::null_mut());
            (self.api.set_capture_title)(title.as_ptr());
        }
    }

    /// Ends the capture `start` began and returns the file written.
    pub fn end(&self, instance: &ash::Instance) -> Result<PathBuf> {
        // SAFETY: as in `start`.
        let ok = unsafe { (self.api.end_frame_capture)(device_pointer(instance), std::ptr::null_mut()) };
        // SAFETY: takes no arguments.
        let n = unsafe { (self.api.get_num_captures)() };
        if ok != 1 || n == 0 {
            return Err(Error::Device(
                "RenderDoc did not write the capture (is the RenderDoc layer enabled for this instance?)".into(),
            ));
        }
        self.capture_path(n - 1)
    }

    /// The file of capture `index` (0 = the first this process made).
    fn capture_path(&self, index: u32) -> Result<PathBuf> {
        let mut length = 0u32;
        // SAFETY: a null path asks for the length only (including the NUL).
        unsafe { (self.api.get_capture)(index, std::ptr::null_mut(), &mut length, std::ptr::null_mut()) };
        let mut buf = vec![0u8; length.max(1) as usize];
        // SAFETY: `buf` holds `length` bytes.
        let found = unsafe { (self.api.get_capture)(index, buf.as_mut_ptr() as *mut c_char, &mut length, std::ptr::null_mut()) };
        let path = CStr::from_bytes_until_nul(&buf).map(|c| c.to_string_lossy().into_owned()).unwrap_or_default();
        if found != 1 || path.is_empty() {
            return Err(Error::Device(format!("RenderDoc has no capture {index}")));
        }
        Ok(PathBuf::from(path))
    }
}

/// RENDERDOC_DEVICEPOINTER_FROM_VKINSTANCE: the dispatch table pointer a
/// dispatchable Vulkan handle points at.
fn device_pointer(instance: &ash::Instance) -> *mut c_void {
    let handle = instance.handle().as_raw() as *const *mut c_void;
    // SAFETY: a VkInstance is a pointer to an object whose first member is
    // the loader's dispatch table pointer.
    unsafe { *handle }
}

/// The `--renderdoc-capture` request: which frame, and the path template.
#[derive(Clone, Debug)]
pub struct CaptureRequest {
    pub frame: u32,
    pub template: PathBuf,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The members of `typedef struct RENDERDOC_API_1_6_0 { … }` in
    /// renderdoc_app.h, a union counted once by its last member.
    fn header_members(header: &str) -> Vec<String> {
        let start = header.find("typedef struct RENDERDOC_API_1_6_0").expect("the 1.6.0 table");
        let body = &header[start..header[start..].find("} RENDERDOC_API_1_6_0;").unwrap() + start];
        let mut members = Vec::new();
        let mut in_union = false;
        for line in body.lines().map(|l| l.split("//").next().unwrap().trim()) {
            if line == "union" {
                in_union = true;
                members.push(String::new());
            } else if line.starts_with('}') {
                in_union = false;
            } else if let Some(decl) = line.strip_prefix("pRENDERDOC_") {
                let name = decl.split_whitespace().nth(1).unwrap().trim_end_matches(';').to_string();
                if in_union {
                    *members.last_mut().unwrap() = name;
                } else {
                    members.push(name);
                }
            }
        }
        members
    }

    #[test]
    fn the_api_table_matches_renderdoc_app_h() {
        assert_eq!(std::mem::size_of::<Api>(), API_MEMBERS.len() * std::mem::size_of::<usize>());
        let path = "/usr/include/renderdoc_app.h";
        let header = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{path}: {e}; install librenderdoc-dev (tools/setup.sh --test does)"));
        assert_eq!(header_members(&header), API_MEMBERS.to_vec());
    }
}
