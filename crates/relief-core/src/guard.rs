//! A last line of defence around third-party parsers: a panic inside one (the `gltf` crate
//! indexes and unwraps some malformed files' fields before its validation sees them) becomes an
//! error naming the file, printed as relief's one line instead of a panic message and a crash.
//! The renderer uses it the same way around wgpu, whose calls panic on a lost device.

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// Whether this thread is inside [`contain`]: the panic hook stays silent there.
    static CONTAINED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`; a panic in it is returned as its message instead of unwinding further, and is not
/// printed (the hook installed once here defers to the previous one outside `contain`).
pub fn contain<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINED.with(Cell::get) {
                previous(info)
            }
        }));
    });
    let outer = CONTAINED.with(|c| c.replace(true));
    let result = catch_unwind(AssertUnwindSafe(f));
    CONTAINED.with(|c| c.set(outer));
    result.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "an internal error".into())
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_panic_becomes_its_message_and_values_pass_through() {
        assert_eq!(super::contain(|| 7), Ok(7));
        let e = super::contain(|| -> u32 { panic!("index {} out of range", 9) }).unwrap_err();
        assert_eq!(e, "index 9 out of range");
        // Nested: the inner one's panic does not leave the outer unguarded.
        let r = super::contain(|| super::contain(|| panic!("inner")).unwrap_err());
        assert_eq!(r.as_deref(), Ok("inner"));
    }
}
