//! Turning wgpu's errors into [`GpuError`] values instead of panics.
//!
//! wgpu reports most failures (out of memory, validation) asynchronously to the device's
//! uncaptured-error handler, whose default panics: a `Queue::write_texture` that runs out of
//! memory or a bind group over a limit would abort the program. vrt wraps every allocation and
//! pipeline creation in an [`ErrorScope`] (out-of-memory, validation and internal filters) and
//! pops it into a `GpuError` that says what was being created and how big.
//!
//! [`DeviceHealth`] records what escapes the scopes: [`DeviceHealth::install`] sets a
//! device-lost callback (`Device::set_device_lost_callback`) on any device, and
//! [`DeviceHealth::install_error_handler`] an uncaptured-error handler that records the
//! error instead of panicking ([`crate::GpuContext`] installs both on the devices it opens; the
//! [`crate::Renderer`] installs the device-lost callback on the device it is given).
//! After the device is lost, every `Renderer` call returns [`GpuError::DeviceLost`]: the
//! caller drops the renderer and its prepared scenes, opens a new device, and prepares the
//! scene it still holds (a [`vrt_core::Scene`] lives on the CPU, so nothing is lost).

use std::sync::{Arc, Mutex};

use crate::GpuError;

/// An error scope catching out-of-memory, validation and internal errors of one operation.
/// Scopes are thread-local in wgpu: push and pop on the thread that does the work. Dropped
/// without [`pop`](Self::pop) (an early `?` return), it pops its three scopes innermost first
/// and discards what they caught.
#[must_use = "pop the scope to learn whether the work failed"]
pub struct ErrorScope {
    /// Out-of-memory, validation, internal: pushed in that order, popped in reverse.
    guards: Vec<wgpu::ErrorScopeGuard>,
}

impl ErrorScope {
    /// On the web (WebGPU) a scope's result is a promise that only the browser's event loop
    /// settles, so no scope is pushed there (a frame never waits): errors reach the
    /// uncaptured-error handler, whose record ([`DeviceHealth::take_uncaptured`]) the page reads.
    #[cfg(target_arch = "wasm32")]
    pub fn push(_: &wgpu::Device) -> Self {
        Self { guards: Vec::new() }
    }

    #[cfg(not(target_arch = "wasm32"))]
    pub fn push(device: &wgpu::Device) -> Self {
        let guards = [wgpu::ErrorFilter::OutOfMemory, wgpu::ErrorFilter::Validation, wgpu::ErrorFilter::Internal].map(|f| device.push_error_scope(f));
        Self { guards: guards.into() }
    }

    /// Pops the scope (innermost first); the first error caught becomes a [`GpuError`] naming
    /// `what` (called only on failure: say what was created and its size there). An
    /// out-of-memory error wins over a validation error caused by it.
    pub fn pop(mut self, what: impl FnOnce() -> String) -> Result<(), GpuError> {
        let mut caught = Vec::new();
        while let Some(g) = self.guards.pop() {
            caught.push(pollster::block_on(g.pop()));
        }
        // caught = [internal, validation, oom]
        match caught.into_iter().rev().flatten().next() {
            None => Ok(()),
            Some(e) => Err(from_wgpu(e, what())),
        }
    }
}

impl Drop for ErrorScope {
    fn drop(&mut self) {
        while let Some(g) = self.guards.pop() {
            drop(g);
        }
    }
}

/// Runs `f` inside an [`ErrorScope`].
pub fn scoped<T>(device: &wgpu::Device, what: impl FnOnce() -> String, f: impl FnOnce() -> T) -> Result<T, GpuError> {
    let scope = ErrorScope::push(device);
    let out = f();
    scope.pop(what)?;
    Ok(out)
}

/// A wgpu error as a [`GpuError`] about `what`.
pub fn from_wgpu(e: wgpu::Error, what: String) -> GpuError {
    match e {
        wgpu::Error::OutOfMemory { source } => GpuError::OutOfMemory { what, detail: source.to_string() },
        wgpu::Error::Validation { description, .. } => GpuError::Validation { what, msg: description.trim_end().to_string() },
        wgpu::Error::Internal { description, .. } => GpuError::Internal { what, msg: description.trim_end().to_string() },
    }
}

/// What happened to a device outside vrt's error scopes.
#[derive(Debug, Default)]
struct HealthState {
    lost: Option<String>,
    uncaptured: Vec<String>,
}

/// Shared record of a device's loss and of errors no scope caught.
#[derive(Clone, Debug, Default)]
pub struct DeviceHealth {
    state: Arc<Mutex<HealthState>>,
}

impl DeviceHealth {
    /// Sets the device-lost callback of `device` and returns the record it writes to.
    /// wgpu keeps one callback per device: this replaces one set before.
    pub fn install(device: &wgpu::Device) -> Self {
        let h = Self::default();
        let state = h.state.clone();
        device.set_device_lost_callback(move |reason, msg| {
            let mut s = state.lock().unwrap_or_else(|e| e.into_inner());
            s.lost = Some(format!("{reason:?}: {msg}"));
        });
        h
    }

    /// Also records errors that no scope caught (wgpu's default handler panics on them).
    pub fn install_error_handler(&self, device: &wgpu::Device) {
        let state = self.state.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut s = state.lock().unwrap_or_else(|e| e.into_inner());
            if s.uncaptured.len() < 64 {
                s.uncaptured.push(e.to_string());
            }
        }));
    }

    /// Why the device was lost, if it was.
    pub fn lost(&self) -> Option<String> {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).lost.clone()
    }

    /// Marks the device as lost (for tests of the recovery path, and after a failed poll).
    pub fn mark_lost(&self, reason: impl Into<String>) {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).lost = Some(reason.into());
    }

    /// `Err(DeviceLost)` once the device is lost.
    pub fn check(&self) -> Result<(), GpuError> {
        match self.lost() {
            Some(reason) => Err(GpuError::DeviceLost { reason }),
            None => Ok(()),
        }
    }

    /// Takes the errors recorded by the uncaptured-error handler since the last call.
    pub fn take_uncaptured(&self) -> Vec<String> {
        std::mem::take(&mut self.state.lock().unwrap_or_else(|e| e.into_inner()).uncaptured)
    }
}
