//! The viewer's keyboard shortcuts: one table, read by the key handler (`app`) and listed in the
//! help window (`panels::help`), so the two cannot disagree.

/// What a shortcut does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    TogglePanels,
    ToggleHelp,
    ToggleSlices,
    Fit,
    ResetView,
    Undo,
    Redo,
}

/// A shortcut: its key, whether Ctrl (and Shift) are held, and what it does (as the help window
/// says it).
pub struct Shortcut {
    pub key: egui::Key,
    pub ctrl: bool,
    pub shift: bool,
    pub action: Action,
    pub text: &'static str,
}

pub const SHORTCUTS: &[Shortcut] = &[
    Shortcut { key: egui::Key::F1, ctrl: false, shift: false, action: Action::TogglePanels, text: "show or hide the side panels" },
    Shortcut { key: egui::Key::Tab, ctrl: true, shift: false, action: Action::TogglePanels, text: "show or hide the side panels" },
    Shortcut { key: egui::Key::H, ctrl: false, shift: false, action: Action::ToggleHelp, text: "show or hide this help" },
    Shortcut { key: egui::Key::S, ctrl: false, shift: false, action: Action::ToggleSlices, text: "show or hide the slice view (axial, coronal, sagittal)" },
    Shortcut { key: egui::Key::F, ctrl: false, shift: false, action: Action::Fit, text: "fit: frame the whole scene (also a double-click on the view)" },
    Shortcut { key: egui::Key::R, ctrl: false, shift: false, action: Action::ResetView, text: "reset the view to the camera it opened with" },
    Shortcut { key: egui::Key::Z, ctrl: true, shift: false, action: Action::Undo, text: "undo the last representation, level or camera change" },
    Shortcut { key: egui::Key::Z, ctrl: true, shift: true, action: Action::Redo, text: "redo what was undone" },
];

/// Pointer controls on the view, listed with the shortcuts.
pub const POINTER: &[(&str, &str)] = &[
    ("left drag", "orbit"),
    ("right or middle drag", "pan"),
    ("wheel", "zoom"),
    ("double-click", "fit"),
    ("drag on the level histogram", "move the level (Shift: a tenth as fast)"),
];

/// The label of a shortcut's key, e.g. "Ctrl+Tab".
pub fn key_label(s: &Shortcut) -> String {
    format!("{}{}{}", if s.ctrl { "Ctrl+" } else { "" }, if s.shift { "Shift+" } else { "" }, s.key.name())
}

/// The actions whose keys were pressed this frame (letter keys only while no text field takes
/// the keyboard). The modifiers are the key event's own (a synthetic event of the test script
/// carries them; egui's current modifier state may not).
pub fn pressed(ctx: &egui::Context) -> Vec<Action> {
    let typing = ctx.egui_wants_keyboard_input();
    ctx.input(|i| {
        let mut out = Vec::new();
        for e in &i.events {
            let egui::Event::Key { key, pressed: true, repeat: false, modifiers, .. } = e else { continue };
            let ctrl = modifiers.ctrl || modifiers.command;
            // Shift tells Ctrl shortcuts apart (Ctrl+Z, Ctrl+Shift+Z); plain keys ignore it.
            for s in SHORTCUTS.iter().filter(|s| s.key == *key && s.ctrl == ctrl && (!s.ctrl || s.shift == modifiers.shift)) {
                if !(typing && !s.ctrl && s.key != egui::Key::F1) {
                    out.push(s.action);
                }
            }
        }
        out
    })
}
