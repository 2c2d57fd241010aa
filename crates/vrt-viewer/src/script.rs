//! Scripted test mode: a list of steps the app runs frame by frame (for CI under Xvfb).
//!
//! Script syntax: one step per line or `;`-separated; `#` starts a comment.
//!
//! ```text
//! at-launch              # first step only: start at the first frame (else after loading)
//! wait-loaded            # until every queued file is loaded and the scene is on the GPU
//! frames N               # render N frames
//! screenshot PATH        # save the render texture as PNG
//! window-screenshot PATH # save the whole window (UI included) as PNG
//! set KEY VALUE          # ao|shadows|volume-shadows|transparency|ess|progressive|panels on|off,
//!                        # step F, adaptive-step F, light-intensity F (every light),
//!                        # ao-radius F, ao-directions N, ao-steps N, ao-strength F, scale F,
//!                        # level F | level-sigma F | level-width F (volume instance 0's
//!                        # level slider: its first isosurface's level when it shows
//!                        # isosurfaces, else the transfer function), dvr on|off, lit on|off,
//!                        # self-shadows on|off,
//!                        # iso on|off (off: DVR with the density preset), iso-opacity F
//!                        # (volume instance 0),
//!                        # mesh-scale F (multiplies mesh instance 0's size about its centre),
//!                        # scene-clip off|NX,NY,NZ[,surfaces] (one scene clipping plane through
//!                        # the scene's centre), scene-clip-offset F (plane 0 moved to F times
//!                        # the scene's half extent along its normal, -1..1),
//!                        # reduce-while-moving on|off, gpu-timing on|off, tolerant-clicks on|off,
//!                        # debug-long-frame MS (the next rendered frame takes MS longer),
//!                        # debug-lose-device mark|destroy (a device loss: recorded, or the
//!                        # renderer's own device destroyed), debug-slow-render MS (every frame
//!                        # on the render thread takes MS longer), debug-no-render on|off
//!                        # (nothing renders; wait-loaded then waits for the upload only),
//!                        # filter F[,F...] (the
//!                        # "filtered copy" of volume instance 0, e.g. gaussian:1.5), slices on|off,
//!                        # head-light on|off, save-png WxH:PATH (the Save PNG dialog's Save),
//!                        # window-size WxH (points; as a user's resize), record DIR|off
//!                        # (the Record button, recording into DIR), keyframe add|clear,
//!                        # export-camera-path PATH (the scene file with the keyframes)
//! expect KEY VALUE       # fail unless: panels on|off, size-warning on|off, iso on|off (volume
//!                        # instance 0 shows isosurfaces), dvr on|off, device-restarts N,
//!                        # prepares N (scene uploads so far), scene-clip-planes N,
//!                        # compiling on|off (pipelines still building), frame-out on|off (a
//!                        # frame is out on the render thread), pictures-since-mark N,
//!                        # help on|off (the help window shows), slice on|off (the slice view),
//!                        # volumes N (volume instances), camera-home on|off (the camera is the
//!                        # one the scene opened with), left-panel-fits on|off (the left side
//!                        # panel is at least as wide as its content's natural width: its widest
//!                        # unwrapped row), left-panel-clipped on|off (a control runs past its
//!                        # edge); right-panel-fits, right-panel-clipped likewise
//! fit                    # the toolbar's Fit
//! frame volume|mesh I    # the object list's "frame" button of one instance
//! click-on NAME [MS]     # click the named toolbar widget (panels, scene-panel, render-panel);
//!                        # with MS, the frame between press and release takes MS longer
//! orbit DX DY            # synthetic orbit drag in pixels (also: drag DX DY)
//! pan DX DY              # synthetic pan drag in pixels
//! zoom DELTA             # synthetic wheel delta (positive = in)
//! mouse-drag X0 Y0 X1 Y1 [left|right|middle]  # real pointer events (window points), over frames
//! click X Y [left|right|middle]
//! scroll X Y DY          # mouse wheel at (X, Y), DY points (positive = zoom in)
//! open PATH              # start loading a file in the background (as the Open button)
//! drop PATH              # a file dropped on the window (through egui's dropped_files)
//! expect-error           # fail unless an error was reported since the last expect-error
//! save-scene PATH        # write the scene file
//! type TEXT              # text typed into the focused widget, a character per frame
//! key [ctrl+|shift+|alt+]NAME  # a key press and release (Enter, Escape, F1, H, ...)
//! mark                   # remember the picture and UI frame counts and the time
//! sleep MS               # wait MS milliseconds while the UI keeps drawing
//! expect-ui-rate N       # fail unless the UI drew >= N frames a second since the mark
//! exit                   # close the viewer (exit status 0, or 1 if a step failed)
//! ```

use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    WaitLoaded,
    Frames(u32),
    Screenshot(PathBuf),
    WindowScreenshot(PathBuf),
    Set(String, String),
    MouseDrag {
        from: (f32, f32),
        to: (f32, f32),
        button: Button,
    },
    Click {
        at: (f32, f32),
        button: Button,
    },
    /// Click a named widget; the frame between press and release sleeps `hold_ms`.
    ClickOn {
        name: String,
        hold_ms: u64,
    },
    Expect(String, String),
    Fit,
    Frame {
        mesh: bool,
        index: usize,
    },
    Scroll {
        at: (f32, f32),
        dy: f32,
    },
    Orbit(f32, f32),
    Pan(f32, f32),
    Zoom(f32),
    Open(PathBuf),
    Drop(PathBuf),
    ExpectError,
    SaveScene(PathBuf),
    /// Type text into the focused widget, one character per frame.
    Type(String),
    /// Press and release a key (`Key::from_name`: Enter, Escape, F1, A, ...), with modifiers
    /// given as `ctrl+`, `shift+`, `alt+` prefixes.
    Key(String),
    /// Remember the picture and UI frame counts and the time (for `expect pictures-since-mark`
    /// and `expect-ui-rate`).
    Mark,
    /// Wait this many milliseconds (UI frames keep coming).
    Sleep(u64),
    /// Fail unless the UI drew at least this many frames per second since the last `mark`.
    ExpectUiRate(f32),
    /// First in a script: run from the first frame (else the script waits for loading first).
    AtLaunch,
    Exit,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Button {
    Left,
    Right,
    Middle,
}

fn button(arg: Option<&&str>) -> Result<Button, String> {
    match arg.map(|s| s.to_ascii_lowercase()).as_deref() {
        None | Some("left") | Some("primary") => Ok(Button::Left),
        Some("right") | Some("secondary") => Ok(Button::Right),
        Some("middle") => Ok(Button::Middle),
        Some(o) => Err(format!("unknown mouse button {o:?}")),
    }
}

fn nums(args: &[&str], n: usize, what: &str) -> Result<Vec<f32>, String> {
    if args.len() < n {
        return Err(format!("{what} needs {n} numbers, got {args:?}"));
    }
    args[..n].iter().map(|a| a.parse::<f32>().map_err(|_| format!("{what}: bad number {a:?}"))).collect()
}

fn two(args: &[&str], what: &str) -> Result<(f32, f32), String> {
    let joined = args.join(" ");
    let parts: Vec<&str> = joined.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
    match parts.as_slice() {
        [a, b] => Ok((a.parse().map_err(|_| format!("{what}: bad number {a:?}"))?, b.parse().map_err(|_| format!("{what}: bad number {b:?}"))?)),
        _ => Err(format!("{what} needs two numbers DX DY (or DX,DY), got {joined:?}")),
    }
}

/// Parses script text.
pub fn parse(text: &str) -> Result<Vec<Step>, String> {
    let mut out = Vec::new();
    for raw in text.split(['\n', ';']) {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let cmd = words.next().unwrap_or("").to_ascii_lowercase();
        let args: Vec<&str> = words.collect();
        let rest = || -> Result<PathBuf, String> {
            if args.is_empty() {
                Err(format!("{cmd} needs a path"))
            } else {
                Ok(PathBuf::from(args.join(" ")))
            }
        };
        let step = match cmd.as_str() {
            "wait-loaded" | "wait_loaded" => Step::WaitLoaded,
            "frames" | "wait" => Step::Frames(args.first().ok_or("frames needs a count")?.parse().map_err(|_| format!("frames: bad count in {line:?}"))?),
            "screenshot" => Step::Screenshot(rest()?),
            "window-screenshot" | "window_screenshot" => Step::WindowScreenshot(rest()?),
            "set" => match args.as_slice() {
                [k, v] => Step::Set(k.to_ascii_lowercase(), v.to_string()),
                _ => return Err(format!("set needs KEY VALUE, got {line:?}")),
            },
            "expect" => match args.as_slice() {
                [k, v] => Step::Expect(k.to_ascii_lowercase(), v.to_ascii_lowercase()),
                _ => return Err(format!("expect needs KEY VALUE, got {line:?}")),
            },
            "fit" => Step::Fit,
            "frame" => match args.as_slice() {
                [kind, i] if kind.eq_ignore_ascii_case("volume") || kind.eq_ignore_ascii_case("mesh") => {
                    Step::Frame { mesh: kind.eq_ignore_ascii_case("mesh"), index: i.parse().map_err(|_| format!("frame: bad index in {line:?}"))? }
                }
                _ => return Err(format!("frame needs volume|mesh INDEX, got {line:?}")),
            },
            "click-on" | "click_on" => match args.as_slice() {
                [name] => Step::ClickOn { name: name.to_string(), hold_ms: 0 },
                [name, ms] => Step::ClickOn { name: name.to_string(), hold_ms: ms.parse().map_err(|_| format!("click-on: bad milliseconds in {line:?}"))? },
                _ => return Err(format!("click-on needs NAME [MS], got {line:?}")),
            },
            "orbit" | "drag" => {
                let (a, b) = two(&args, "orbit")?;
                Step::Orbit(a, b)
            }
            "mouse-drag" | "mouse_drag" => {
                let v = nums(&args, 4, "mouse-drag")?;
                Step::MouseDrag { from: (v[0], v[1]), to: (v[2], v[3]), button: button(args.get(4))? }
            }
            "click" => {
                let v = nums(&args, 2, "click")?;
                Step::Click { at: (v[0], v[1]), button: button(args.get(2))? }
            }
            "scroll" => {
                let v = nums(&args, 3, "scroll")?;
                Step::Scroll { at: (v[0], v[1]), dy: v[2] }
            }
            "pan" => {
                let (a, b) = two(&args, "pan")?;
                Step::Pan(a, b)
            }
            "zoom" => Step::Zoom(args.first().ok_or("zoom needs a delta")?.parse().map_err(|_| format!("zoom: bad delta in {line:?}"))?),
            "open" => Step::Open(rest()?),
            "drop" => Step::Drop(rest()?),
            "expect-error" | "expect_error" => Step::ExpectError,
            "save-scene" | "save_scene" => Step::SaveScene(rest()?),
            "type" => Step::Type(args.join(" ")),
            "key" => Step::Key(args.first().ok_or("key needs a key name, e.g. Enter")?.to_string()),
            "mark" => Step::Mark,
            "at-launch" | "at_launch" => Step::AtLaunch,
            "sleep" => Step::Sleep(args.first().ok_or("sleep needs milliseconds")?.parse().map_err(|_| format!("sleep: bad milliseconds in {line:?}"))?),
            "expect-ui-rate" | "expect_ui_rate" => Step::ExpectUiRate(
                args.first().ok_or("expect-ui-rate needs frames per second")?.parse().map_err(|_| format!("expect-ui-rate: bad number in {line:?}"))?,
            ),
            "exit" | "quit" => Step::Exit,
            other => return Err(format!("unknown script step {other:?} in {line:?}")),
        };
        out.push(step);
    }
    Ok(out)
}

/// `--test-script` takes a file path or inline script text.
pub fn load(arg: &str) -> Result<Vec<Step>, String> {
    let p = Path::new(arg);
    if p.is_file() {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        parse(&text).map_err(|e| format!("{}: {e}", p.display()))
    } else {
        parse(arg)
    }
}

/// `shot.png` -> `shot-after-drag.png` (the second screenshot of `--synthetic-drag`).
pub fn after_drag_path(p: &Path) -> PathBuf {
    let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "screenshot".into());
    p.with_file_name(format!("{stem}-after-drag.png"))
}

/// The steps the simple flags stand for: wait for loading, render N frames, screenshot; then the
/// synthetic drag, N more frames and the second screenshot.
pub fn from_flags(screenshot_after: Option<u32>, screenshot: Option<&Path>, drag: Option<(f32, f32)>) -> Vec<Step> {
    let mut s = Vec::new();
    if screenshot.is_none() && screenshot_after.is_none() && drag.is_none() {
        return s;
    }
    let n = screenshot_after.unwrap_or(1).max(1);
    s.push(Step::WaitLoaded);
    s.push(Step::Frames(n));
    if let Some(p) = screenshot {
        s.push(Step::Screenshot(p.to_path_buf()));
    }
    if let Some((dx, dy)) = drag {
        s.push(Step::Orbit(dx, dy));
        s.push(Step::Frames(n));
        if let Some(p) = screenshot {
            s.push(Step::Screenshot(after_drag_path(p)));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_scripts() {
        assert_eq!(parse("set ao on; window-screenshot w.png").unwrap(), vec![Step::Set("ao".into(), "on".into()), Step::WindowScreenshot("w.png".into())]);
        let s = parse("wait-loaded; frames 3\nscreenshot out/a b.png # comment\norbit 10,-5; pan 1 2; zoom -30\nopen x.mrc; expect-error; exit").unwrap();
        assert_eq!(
            s,
            vec![
                Step::WaitLoaded,
                Step::Frames(3),
                Step::Screenshot("out/a b.png".into()),
                Step::Orbit(10.0, -5.0),
                Step::Pan(1.0, 2.0),
                Step::Zoom(-30.0),
                Step::Open("x.mrc".into()),
                Step::ExpectError,
                Step::Exit
            ]
        );
        assert_eq!(
            parse("mouse-drag 1 2 3 4 right; click 5 6; scroll 7 8 -9").unwrap(),
            vec![
                Step::MouseDrag { from: (1.0, 2.0), to: (3.0, 4.0), button: Button::Right },
                Step::Click { at: (5.0, 6.0), button: Button::Left },
                Step::Scroll { at: (7.0, 8.0), dy: -9.0 }
            ]
        );
        assert_eq!(
            parse("expect panels off; fit; frame mesh 1; click-on panels 3000").unwrap(),
            vec![
                Step::Expect("panels".into(), "off".into()),
                Step::Fit,
                Step::Frame { mesh: true, index: 1 },
                Step::ClickOn { name: "panels".into(), hold_ms: 3000 }
            ]
        );
        assert!(parse("frame cube 1").is_err());
        assert!(parse("frobnicate").is_err());
        assert!(parse("orbit 1").is_err());
    }

    #[test]
    fn flags_expand() {
        let s = from_flags(Some(4), Some(Path::new("/tmp/s.png")), Some((80.0, 0.0)));
        assert_eq!(s.last(), Some(&Step::Screenshot("/tmp/s-after-drag.png".into())));
        assert_eq!(s.len(), 6);
        assert!(from_flags(None, None, None).is_empty());
    }
}
