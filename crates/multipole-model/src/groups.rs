//! Lists of values by key in one table (compressed rows), for the flattener's groups of
//! connected variables and the planner's tables over every class and node: a vector per key
//! would be an allocation per key, and a large model has millions.

/// For each key `k < keys`, the values given for it, in the order given.
///
/// The offsets are `u32`: every value stands for a mention of a variable in the flat model,
/// which holds at least one expression node (32 bytes) per mention, so a model with 2³² of them
/// could not be held in memory to be planned.
#[derive(Clone, Debug)]
pub struct Groups<T> {
    starts: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy> Groups<T> {
    /// Builds the table from `pairs`, called twice (to count, then to fill), which must give
    /// the same pairs both times; every key must be below `keys`.
    pub fn build<I>(keys: usize, pairs: impl Fn() -> I) -> Groups<T>
    where
        I: Iterator<Item = (usize, T)>,
    {
        // Each key's count, then (summed over the keys before it) where its values start, at
        // `starts[k + 1]`; each value placed moves it on, to where the key's values end, which
        // is where the next key's start. No second table of places: a large model's tables
        // have millions of keys.
        let mut starts = vec![0u32; keys + 1];
        for (k, _) in pairs() {
            starts[k + 1] += 1;
        }
        let mut total = 0;
        for start in &mut starts[1..] {
            total += std::mem::replace(start, total);
        }
        // Every place is written below; the first value only fills them until then.
        let Some((_, fill)) = pairs().next() else {
            return Groups {
                starts,
                items: Vec::new(),
            };
        };
        let mut items = vec![fill; total as usize];
        for (k, v) in pairs() {
            let next = &mut starts[k + 1];
            items[*next as usize] = v;
            *next += 1;
        }
        Groups { starts, items }
    }

    /// No keys.
    pub fn empty() -> Groups<T> {
        Groups {
            starts: vec![0],
            items: Vec::new(),
        }
    }

    /// No keys, with room for `keys` of them and `items` values.
    pub fn with_capacity(keys: usize, items: usize) -> Groups<T> {
        let mut starts = Vec::with_capacity(keys + 1);
        starts.push(0);
        Groups {
            starts,
            items: Vec::with_capacity(items),
        }
    }

    /// Adds the next key, with `values`.
    pub fn push(&mut self, values: impl IntoIterator<Item = T>) {
        self.items.extend(values);
        self.starts.push(self.items.len() as u32);
    }

    /// How many keys there are.
    pub fn len(&self) -> usize {
        self.starts.len() - 1
    }

    /// Whether there is no key.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values of key `k`.
    pub fn get(&self, k: usize) -> &[T] {
        &self.items[self.starts[k] as usize..self.starts[k + 1] as usize]
    }

    /// The values of each key, in key order.
    pub fn iter(&self) -> impl Iterator<Item = &[T]> {
        (0..self.len()).map(|k| self.get(k))
    }
}

#[cfg(test)]
mod tests {
    use super::Groups;
    use proptest::prelude::*;

    proptest! {
        /// Built in one table, each key holds what a vector per key collects, in the same
        /// order.
        #[test]
        fn a_table_holds_what_a_vector_per_key_would(
            keys in 0usize..40,
            pairs in proptest::collection::vec((0usize..40, any::<u16>()), 0..200),
        ) {
            let pairs: Vec<(usize, u16)> = pairs
                .into_iter()
                .filter(|&(k, _)| k < keys)
                .collect();
            let mut each = vec![Vec::new(); keys];
            for &(k, v) in &pairs {
                each[k].push(v);
            }
            let g = Groups::build(keys, || pairs.iter().copied());
            prop_assert_eq!(g.len(), keys);
            for (k, values) in each.iter().enumerate() {
                prop_assert_eq!(g.get(k), values.as_slice());
            }
        }
    }

    #[test]
    fn values_are_grouped_by_key_in_the_order_given() {
        let pairs = [(2, 'a'), (0, 'b'), (2, 'c'), (3, 'd'), (0, 'e')];
        let g = Groups::build(5, || pairs.iter().copied());
        assert_eq!(g.get(0), ['b', 'e']);
        assert_eq!(g.get(1), [] as [char; 0]);
        assert_eq!(g.get(2), ['a', 'c']);
        assert_eq!(g.get(3), ['d']);
        assert_eq!(g.get(4), [] as [char; 0]);
    }

    #[test]
    fn keys_pushed_in_order_keep_their_values() {
        let mut g = Groups::with_capacity(3, 4);
        g.push([1, 2]);
        g.push([]);
        g.push([3]);
        assert_eq!(g.len(), 3);
        assert_eq!(g.get(0), [1, 2]);
        assert_eq!(g.get(1), [] as [i32; 0]);
        assert_eq!(g.get(2), [3]);
    }

    #[test]
    fn no_keys_no_values() {
        let g: Groups<u32> = Groups::build(0, std::iter::empty);
        assert!(g.items.is_empty());
        assert_eq!(g.starts, [0]);
    }
}
