//! The scripted test mode's harness: everything the viewer holds only because a script drives it
//! (`--test-script`, `--screenshot-after`; the Xvfb tests), in one value that [`ViewerApp`] keeps
//! as `script: Option<ScriptHarness>` instead of as fields of its own. The steps run in
//! [`super::script_runner`].

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::AtomicI32;
use std::sync::Arc;
use std::time::Instant;

use super::script_runner::ScriptRunner;
use super::ViewerApp;
use crate::script::Step;

pub(crate) struct ScriptHarness {
    /// The steps' progress; `None` once the script is done (or while `run_script` runs a step).
    pub(crate) runner: Option<ScriptRunner>,
    /// The script waits for rendered frames: render every frame.
    pub(crate) wants_frames: bool,
    /// The script's next step is a screenshot: no new frame goes out (the target stays home).
    pub(crate) holds_frames: bool,
    /// Synthetic input events of the script, one batch per frame (fed by `raw_input_hook`), each
    /// with the milliseconds its frame should be made longer by (test hook, usually 0).
    pub(crate) input_queue: VecDeque<(Vec<egui::Event>, u64)>,
    /// Files the script drops on the window (fed by `raw_input_hook`).
    pub(crate) pending_drops: Vec<PathBuf>,
    /// A render or GPU error while a script runs: the script fails.
    pub(crate) failure: Option<String>,
    /// Exit status of the process (0 ok, 1 a step failed, 2 no GPU).
    pub(crate) exit_code: Arc<AtomicI32>,
    /// Test hook: the current frame takes this much longer (ms), as a slow render would.
    pub(crate) long_frame_ms: Option<u64>,
    /// Test hook: every frame on the render thread takes this much longer (ms).
    pub(crate) slow_render_ms: u64,
    /// Test hook (`set debug-no-render on`): nothing is rendered (a test of the panels alone
    /// then compiles no pipeline variant for its scene).
    pub(crate) no_render: bool,
}

impl ScriptHarness {
    /// The harness of a script (`None` for none: the viewer runs unscripted).
    pub(crate) fn new(steps: Vec<Step>, exit_code: Arc<AtomicI32>) -> Option<Self> {
        if steps.is_empty() {
            return None;
        }
        let exit_when_done = steps.last() == Some(&Step::Exit);
        let runner = ScriptRunner {
            steps: steps.into(),
            frames_at_start: None,
            errors_seen: 0,
            exit_when_done,
            started: Instant::now(),
            window_shot: None,
            input_started: false,
            mark: None,
            sleep_until: None,
        };
        Some(Self {
            runner: Some(runner),
            wants_frames: false,
            holds_frames: false,
            input_queue: VecDeque::new(),
            pending_drops: Vec::new(),
            failure: None,
            exit_code,
            long_frame_ms: None,
            slow_render_ms: 0,
            no_render: false,
        })
    }
}

impl ViewerApp {
    /// A script is running (not done; false while `run_script` runs a step, as the runner is out).
    pub(crate) fn scripted(&self) -> bool {
        self.script.as_ref().is_some_and(|h| h.runner.is_some())
    }

    /// The harness, inside `run_script` (which runs only when there is one).
    pub(crate) fn harness(&mut self) -> &mut ScriptHarness {
        self.script.as_mut().expect("run_script runs only with a script harness")
    }
}
