//! Reading and writing the caller's memory: every pointer is checked for NULL and alignment, every
//! tagged struct for its `struct_type` and `struct_size`, every array length for overflow, before
//! anything is read. Nothing here keeps a pointer past the call: values are copied out.

use std::ffi::{c_char, CStr};

use crate::error::CapiError;
use crate::types::Tagged;

/// The most bytes a tagged struct may claim (a larger `struct_size` is garbage, not a newer header).
const MAX_STRUCT_SIZE: u32 = 4096;

fn check_aligned<T>(func: &'static str, arg: &str, p: *const T) -> Result<(), CapiError> {
    if p.is_aligned() {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            arg,
            format!(
                "= {p:p} is not aligned to {} bytes",
                std::mem::align_of::<T>()
            ),
        ))
    }
}

/// Checks `struct_type` and `struct_size` of a tagged struct at `p` (non-null and aligned).
///
/// # Safety
/// `p` is valid for reading the 8-byte header.
unsafe fn check_header<T: Tagged>(
    func: &'static str,
    arg: &str,
    p: *const T,
) -> Result<(), CapiError> {
    // SAFETY: every tagged struct starts with `uint32_t struct_type, struct_size` (caller's
    // contract: `p` points to one, at least its header readable).
    let (ty, size) = unsafe {
        let h = p.cast::<u32>();
        (h.read(), h.add(1).read())
    };
    if ty != T::TYPE {
        return Err(CapiError::invalid(
            func,
            format!("{arg}->struct_type"),
            format!(
                "= {ty:#x} is not SKIN_STRUCT_{} ({:#x}): this is not a {}",
                T::NAME.trim_start_matches("skin_").to_uppercase(),
                T::TYPE,
                T::NAME
            ),
        ));
    }
    let ours = std::mem::size_of::<T>() as u32;
    if size < ours || size > MAX_STRUCT_SIZE {
        return Err(CapiError::invalid(
            func,
            format!("{arg}->struct_size"),
            format!(
                "= {size}, but sizeof({}) is {ours}: set it to sizeof({})",
                T::NAME,
                T::NAME
            ),
        ));
    }
    Ok(())
}

/// A required tagged struct, copied.
///
/// # Safety
/// `p` is NULL or points to a readable `T` of at least its declared `struct_size`.
pub(crate) unsafe fn read<T: Tagged>(
    func: &'static str,
    arg: &str,
    p: *const T,
) -> Result<T, CapiError> {
    // SAFETY: forwarded.
    unsafe { read_optional(func, arg, p) }?.ok_or_else(|| CapiError::null(func, arg))
}

/// An optional tagged struct (NULL = `None`), copied.
///
/// # Safety
/// As [`read`].
pub(crate) unsafe fn read_optional<T: Tagged>(
    func: &'static str,
    arg: &str,
    p: *const T,
) -> Result<Option<T>, CapiError> {
    if p.is_null() {
        return Ok(None);
    }
    check_aligned(func, arg, p)?;
    // SAFETY: non-null, aligned, readable (caller's contract).
    unsafe { check_header(func, arg, p) }?;
    // SAFETY: the caller's struct holds at least size_of::<T>() bytes (struct_size checked).
    Ok(Some(unsafe { p.read() }))
}

/// Writes an output tagged struct (the caller set its `struct_type` and `struct_size`); the
/// caller's header is kept. NULL is allowed when `optional`.
///
/// # Safety
/// `p` is NULL or points to a writable `T` of at least its declared `struct_size`.
pub(crate) unsafe fn write<T: Tagged>(
    func: &'static str,
    arg: &str,
    p: *mut T,
    value: T,
) -> Result<(), CapiError> {
    check_aligned(func, arg, p)?;
    // SAFETY: caller's contract.
    unsafe { check_header(func, arg, p) }?;
    // SAFETY: checked writable for size_of::<T>() bytes; the header written back is the caller's.
    unsafe {
        let header = p.cast::<[u32; 2]>().read();
        p.write(value);
        p.cast::<[u32; 2]>().write(header);
    }
    Ok(())
}

/// Checks an optional output struct before any work, so a bad one fails without side effects.
///
/// # Safety
/// As [`write`].
pub(crate) unsafe fn check_output<T: Tagged>(
    func: &'static str,
    arg: &str,
    p: *mut T,
) -> Result<(), CapiError> {
    if p.is_null() {
        return Ok(());
    }
    check_aligned(func, arg, p)?;
    // SAFETY: caller's contract.
    unsafe { check_header(func, arg, p.cast_const()) }
}

/// `len` elements at `p` (`p` may be NULL only when `len` is 0), borrowed for the call.
///
/// # Safety
/// `p` is NULL or valid for reading `len` elements for `'a`.
pub(crate) unsafe fn slice<'a, T>(
    func: &'static str,
    arg: &str,
    p: *const T,
    len: usize,
) -> Result<&'a [T], CapiError> {
    if len == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(CapiError::null(func, arg));
    }
    check_aligned(func, arg, p)?;
    if len
        .checked_mul(std::mem::size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(CapiError::invalid(
            func,
            arg,
            format!("holds {len} elements: more than memory can"),
        ));
    }
    // SAFETY: non-null, aligned, in range of isize, readable for len elements (caller's contract).
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// An array of `[f32; N]` given as `count * N` floats.
///
/// # Safety
/// As [`slice`], for `count * N` floats.
pub(crate) unsafe fn vectors<'a, const N: usize>(
    func: &'static str,
    arg: &str,
    p: *const f32,
    count: usize,
) -> Result<&'a [[f32; N]], CapiError> {
    let n = count
        .checked_mul(N)
        .ok_or_else(|| CapiError::invalid(func, arg, format!("count {count} x {N} overflows")))?;
    // SAFETY: forwarded.
    let flat: &[f32] = unsafe { slice(func, arg, p, n) }?;
    // SAFETY: [f32; N] has the size and alignment of N f32s; the length is a multiple of N.
    Ok(unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<[f32; N]>(), count) })
}

/// A required NUL-terminated UTF-8 string.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for `'a`.
pub(crate) unsafe fn required_str<'a>(
    func: &'static str,
    arg: &str,
    p: *const c_char,
) -> Result<&'a str, CapiError> {
    // SAFETY: forwarded.
    unsafe { optional_str(func, arg, p) }?.ok_or_else(|| CapiError::null(func, arg))
}

/// An optional NUL-terminated UTF-8 string (NULL = `None`).
///
/// # Safety
/// As [`required_str`].
pub(crate) unsafe fn optional_str<'a>(
    func: &'static str,
    arg: &str,
    p: *const c_char,
) -> Result<Option<&'a str>, CapiError> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: non-null and NUL-terminated (caller's contract).
    let bytes = unsafe { CStr::from_ptr(p) };
    bytes
        .to_str()
        .map(Some)
        .map_err(|source| CapiError::NotUtf8 {
            func,
            arg: arg.to_string(),
            source,
        })
}

/// Checks an output-handle slot and sets `*out = NULL`, so the caller never sees a stale handle
/// after a failure.
///
/// # Safety
/// `out` is NULL or valid for a pointer-sized write.
pub(crate) unsafe fn out_slot<'a, T>(
    func: &'static str,
    arg: &str,
    out: *mut *mut T,
) -> Result<&'a mut *mut T, CapiError> {
    check_aligned(func, arg, out)?;
    // SAFETY: aligned; non-null is checked by `as_mut`; writable by the caller's contract.
    let slot = unsafe { out.as_mut() }.ok_or_else(|| CapiError::null(func, arg))?;
    *slot = std::ptr::null_mut();
    Ok(slot)
}

/// Writes one plain value through a required output pointer (raw write: the caller may pass the
/// same pointer for two outputs; the later write wins).
///
/// # Safety
/// `p` is NULL or valid for a write of `T`.
pub(crate) unsafe fn write_value<T>(
    func: &'static str,
    arg: &str,
    p: *mut T,
    value: T,
) -> Result<(), CapiError> {
    if p.is_null() {
        return Err(CapiError::null(func, arg));
    }
    check_aligned(func, arg, p)?;
    // SAFETY: non-null, aligned, writable (caller's contract). No reference is formed, so two
    // output arguments that alias are not undefined behaviour.
    unsafe { p.write(value) };
    Ok(())
}

/// Checks that a required output pointer can be written, before any work.
pub(crate) fn check_value_ptr<T>(
    func: &'static str,
    arg: &str,
    p: *mut T,
) -> Result<(), CapiError> {
    if p.is_null() {
        return Err(CapiError::null(func, arg));
    }
    check_aligned(func, arg, p)
}

/// Copies `s` into `buf[..len]` as a NUL-terminated string, cut at a UTF-8 character boundary
/// when it does not fit. Returns whether all of it fit.
///
/// # Safety
/// `buf` is valid for `len` byte writes (it may be NULL only when `len == 0`).
pub(crate) unsafe fn write_c_string(s: &str, buf: *mut c_char, len: usize) -> bool {
    if buf.is_null() || len == 0 {
        return false;
    }
    let mut n = s.len().min(len - 1);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: n + 1 <= len bytes, which the caller guarantees are writable; `s` does not overlap
    // a buffer the caller owns.
    unsafe {
        std::ptr::copy_nonoverlapping(s.as_ptr(), buf.cast::<u8>(), n);
        *buf.add(n) = 0;
    }
    n == s.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_c_string_cuts_at_a_char_boundary() {
        let mut buf = [0x55 as c_char; 4];
        // "aé" is 3 bytes; with 3 bytes of room only "a" + NUL fit, not half of 'é'.
        // SAFETY: buf has 3 writable bytes (we pass len 3 of 4).
        let fit = unsafe { write_c_string("aé", buf.as_mut_ptr(), 3) };
        assert!(!fit);
        assert_eq!(buf[0] as u8, b'a');
        assert_eq!(buf[1], 0);
        // SAFETY: buf has 4 writable bytes.
        let fit = unsafe { write_c_string("aé", buf.as_mut_ptr(), 4) };
        assert!(fit);
        assert_eq!(&buf.map(|c| c as u8), &[b'a', 0xC3, 0xA9, 0]);
    }
}
