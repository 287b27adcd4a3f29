//! Heap accounting for [`super::Engine::memory_bytes`]: each sub-struct sums its own buffers
//! with [`vec_bytes`], so the figure follows the structs instead of a hand-kept list.

/// Heap bytes of a vector's buffer (its capacity, not its length).
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}
