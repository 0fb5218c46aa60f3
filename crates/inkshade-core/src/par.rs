//! Data parallelism, with or without rayon.
//!
//! Every parallel loop of the crate goes through this module: `use crate::par::prelude::*` in
//! place of `rayon::prelude::*`, and [`join`] and [`current_num_threads`] in place of rayon's.
//! With the `parallel` feature (on by default) they are rayon's own items. Without it they are
//! the sequential equivalents below, so the same source builds with no thread pool and gives the
//! same results:
//!
//! - every parallel loop of the crate is written so that its result does not depend on how the
//!   work is split (reductions are associative and commutative, or ordered by `collect`), which
//!   is what makes rayon's output deterministic in the first place; a sequential run is one more
//!   way of splitting it, into one piece;
//! - rayon's `fold(identity, op)` yields one accumulator per piece of work; sequentially there is
//!   one piece, so it yields one accumulator, and the `reduce` after it sees a single item;
//! - `with_min_len` only tunes the splitting and does nothing here.
//!
//! The sequential iterator [`Seq`] wraps a standard iterator. Its inherent methods shadow the
//! standard ones whose rayon namesakes take other arguments (`fold`, `reduce`), and
//! the adaptors return a `Seq` again, so a chain written for rayon keeps compiling; everything
//! else (`collect`, `sum`, `count`, `for_each`, `min_by_key`, ...) is [`Iterator`]'s.

#[cfg(feature = "parallel")]
pub use rayon::{current_num_threads, join};

/// Parallel iterators: rayon's prelude, or its sequential stand-in.
pub mod prelude {
    #[cfg(feature = "parallel")]
    pub use rayon::prelude::*;

    #[cfg(not(feature = "parallel"))]
    pub use super::seq::{
        IntoParallelIterator, MultiZip, ParallelExtend, ParallelSlice, ParallelSliceMut,
    };
}

#[cfg(not(feature = "parallel"))]
pub use seq::{current_num_threads, join};

#[cfg(not(feature = "parallel"))]
mod seq {
    /// Runs `a` then `b` on this thread (rayon's `join` without the pool).
    pub fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA,
        B: FnOnce() -> RB,
    {
        let ra = a();
        (ra, b())
    }

    /// One thread does all the work.
    pub fn current_num_threads() -> usize {
        1
    }

    /// A standard iterator standing in for a rayon parallel iterator.
    #[derive(Clone, Debug)]
    pub struct Seq<I>(pub I);

    impl<I: Iterator> Iterator for Seq<I> {
        type Item = I::Item;
        fn next(&mut self) -> Option<I::Item> {
            self.0.next()
        }
        fn size_hint(&self) -> (usize, Option<usize>) {
            self.0.size_hint()
        }
    }

    impl<I: DoubleEndedIterator> DoubleEndedIterator for Seq<I> {
        fn next_back(&mut self) -> Option<I::Item> {
            self.0.next_back()
        }
    }

    impl<I: ExactSizeIterator> ExactSizeIterator for Seq<I> {}

    impl<I: Iterator> Seq<I> {
        /// rayon's `map`.
        pub fn map<B, F: FnMut(I::Item) -> B>(self, f: F) -> Seq<std::iter::Map<I, F>> {
            Seq(self.0.map(f))
        }
        /// rayon's `filter`.
        pub fn filter<F: FnMut(&I::Item) -> bool>(self, f: F) -> Seq<std::iter::Filter<I, F>> {
            Seq(self.0.filter(f))
        }
        /// rayon's `filter_map`.
        pub fn filter_map<B, F: FnMut(I::Item) -> Option<B>>(
            self,
            f: F,
        ) -> Seq<std::iter::FilterMap<I, F>> {
            Seq(self.0.filter_map(f))
        }
        /// rayon's `enumerate`.
        pub fn enumerate(self) -> Seq<std::iter::Enumerate<I>> {
            Seq(self.0.enumerate())
        }
        /// rayon's `zip`.
        pub fn zip<J: IntoIterator>(self, other: J) -> Seq<std::iter::Zip<I, J::IntoIter>> {
            Seq(self.0.zip(other))
        }
        /// rayon's `flat_map_iter`: a standard iterator per item.
        pub fn flat_map_iter<U: IntoIterator, F: FnMut(I::Item) -> U>(
            self,
            f: F,
        ) -> Seq<std::iter::FlatMap<I, U, F>> {
            Seq(self.0.flat_map(f))
        }
        /// rayon's `collect_into_vec`: `v` holds the items, in order.
        pub fn collect_into_vec(self, v: &mut Vec<I::Item>) {
            v.clear();
            v.extend(self.0);
        }
        /// Tunes rayon's splitting; nothing to do here.
        pub fn with_min_len(self, _len: usize) -> Self {
            self
        }
        /// rayon's `fold`: one accumulator per piece of work, and here there is one piece.
        pub fn fold<T, ID: Fn() -> T, F: FnMut(T, I::Item) -> T>(
            self,
            identity: ID,
            f: F,
        ) -> Seq<std::iter::Once<T>> {
            Seq(std::iter::once(self.0.fold(identity(), f)))
        }
        /// rayon's `reduce`: `identity()` for no items.
        pub fn reduce<ID: Fn() -> I::Item, F: FnMut(I::Item, I::Item) -> I::Item>(
            self,
            identity: ID,
            f: F,
        ) -> I::Item {
            self.0.fold(identity(), f)
        }
        /// rayon's `reduce_with`: `None` for no items.
        pub fn reduce_with<F: FnMut(I::Item, I::Item) -> I::Item>(self, f: F) -> Option<I::Item> {
            self.0.reduce(f)
        }
    }

    /// `into_par_iter` on anything iterable (ranges, vectors).
    pub trait IntoParallelIterator: IntoIterator + Sized {
        /// The items, in order, on this thread.
        fn into_par_iter(self) -> Seq<Self::IntoIter> {
            Seq(self.into_iter())
        }
    }
    impl<T: IntoIterator> IntoParallelIterator for T {}

    /// rayon's `into_par_iter` on a tuple of iterables (its multi-zip): tuples of items, in
    /// order, as long as the shortest.
    pub trait MultiZip {
        /// The tuples of items.
        type Item;
        /// The items of every member in step.
        fn into_par_iter(self) -> Seq<impl Iterator<Item = Self::Item>>;
    }
    impl<A: IntoIterator, B: IntoIterator> MultiZip for (A, B) {
        type Item = (A::Item, B::Item);
        fn into_par_iter(self) -> Seq<impl Iterator<Item = Self::Item>> {
            Seq(self.0.into_iter().zip(self.1))
        }
    }
    impl<A: IntoIterator, B: IntoIterator, C: IntoIterator> MultiZip for (A, B, C) {
        type Item = (A::Item, B::Item, C::Item);
        fn into_par_iter(self) -> Seq<impl Iterator<Item = Self::Item>> {
            Seq(self
                .0
                .into_iter()
                .zip(self.1)
                .zip(self.2)
                .map(|((a, b), c)| (a, b, c)))
        }
    }
    impl<A: IntoIterator, B: IntoIterator, C: IntoIterator, D: IntoIterator> MultiZip for (A, B, C, D) {
        type Item = (A::Item, B::Item, C::Item, D::Item);
        fn into_par_iter(self) -> Seq<impl Iterator<Item = Self::Item>> {
            Seq(self
                .0
                .into_iter()
                .zip(self.1)
                .zip(self.2)
                .zip(self.3)
                .map(|(((a, b), c), d)| (a, b, c, d)))
        }
    }

    /// rayon's slice methods, sequential.
    pub trait ParallelSlice<T> {
        /// The items, in order.
        fn par_iter(&self) -> Seq<std::slice::Iter<'_, T>>;
        /// Chunks of `n` items, in order.
        fn par_chunks(&self, n: usize) -> Seq<std::slice::Chunks<'_, T>>;
        /// Windows of `n` items, in order.
        fn par_windows(&self, n: usize) -> Seq<std::slice::Windows<'_, T>>;
    }
    impl<T> ParallelSlice<T> for [T] {
        fn par_iter(&self) -> Seq<std::slice::Iter<'_, T>> {
            Seq(self.iter())
        }
        fn par_chunks(&self, n: usize) -> Seq<std::slice::Chunks<'_, T>> {
            Seq(self.chunks(n))
        }
        fn par_windows(&self, n: usize) -> Seq<std::slice::Windows<'_, T>> {
            Seq(self.windows(n))
        }
    }

    /// rayon's mutable slice methods, sequential.
    pub trait ParallelSliceMut<T> {
        /// The items, in order, mutably.
        fn par_iter_mut(&mut self) -> Seq<std::slice::IterMut<'_, T>>;
        /// Chunks of `n` items, in order, mutably.
        fn par_chunks_mut(&mut self, n: usize) -> Seq<std::slice::ChunksMut<'_, T>>;
        /// `sort_unstable`.
        fn par_sort_unstable(&mut self)
        where
            T: Ord;
        /// `sort_unstable_by_key`.
        fn par_sort_unstable_by_key<K: Ord, F: FnMut(&T) -> K>(&mut self, f: F);
    }
    impl<T> ParallelSliceMut<T> for [T] {
        fn par_iter_mut(&mut self) -> Seq<std::slice::IterMut<'_, T>> {
            Seq(self.iter_mut())
        }
        fn par_chunks_mut(&mut self, n: usize) -> Seq<std::slice::ChunksMut<'_, T>> {
            Seq(self.chunks_mut(n))
        }
        fn par_sort_unstable(&mut self)
        where
            T: Ord,
        {
            self.sort_unstable()
        }
        fn par_sort_unstable_by_key<K: Ord, F: FnMut(&T) -> K>(&mut self, f: F) {
            self.sort_unstable_by_key(f)
        }
    }

    /// rayon's `par_extend`, sequential.
    pub trait ParallelExtend<T> {
        /// Appends the items in order.
        fn par_extend<I: IntoIterator<Item = T>>(&mut self, items: I);
    }
    impl<T> ParallelExtend<T> for Vec<T> {
        fn par_extend<I: IntoIterator<Item = T>>(&mut self, items: I) {
            self.extend(items)
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn fold_then_reduce_matches_the_plain_sum() {
            let v: Vec<u64> = (1..=100).collect();
            let s = v
                .par_iter()
                .fold(|| 0u64, |a, &x| a + x)
                .reduce(|| 0, |a, b| a + b);
            assert_eq!(s, 5050);
            assert_eq!(
                Vec::<u64>::new()
                    .par_iter()
                    .map(|&x| x)
                    .reduce(|| 7, |a, b| a + b),
                7
            );
        }

        #[test]
        fn chains_keep_order() {
            let v: Vec<usize> = (0..10usize)
                .into_par_iter()
                .with_min_len(4)
                .map(|x| x * 2)
                .filter(|x| x % 3 != 0)
                .collect();
            assert_eq!(v, [2, 4, 8, 10, 14, 16]);
            let mut w = vec![3, 1, 2];
            w.par_sort_unstable();
            w.par_extend([9, 8]);
            assert_eq!(w, [1, 2, 3, 9, 8]);
            assert_eq!(join(|| 1, || 2), (1, 2));
        }
    }
}
