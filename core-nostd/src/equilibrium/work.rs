//! A call's work budget: how many units of the solver's work one call of the library (a
//! solve, or a simulator's step, refresh or load with all its solves) may spend.
//!
//! A unit is one evaluation of the network (every element's force and energy at trial
//! positions: a solve's start and each line-search trial), one assembly and
//! factorisation of the tangent (each Newton step and each shifted retry of it), or one
//! fiber sub-step's own work in a simulator's step (activations, fiber motions, error
//! estimate). Between two units the work is loops over the network's nodes and elements
//! only, so a call's instructions are at most a fixed part plus `max_work` times the
//! dearest unit; docs/c-abi-and-firmware.md states both for each built-in model on the
//! Cortex-M4F, as measured.
//! Every loop of the solver is bounded without a budget too (iterations, halvings, shifts,
//! sub-steps), but their product is millions of units; the budget makes the worst case a
//! number a stimulator's period can allow.

/// The units a call has spent against its budget.
///
/// ```
/// use tendon_core::equilibrium::Work;
///
/// let mut work = Work::new(2);
/// assert!(work.take() && work.take());
/// assert!(!work.take(), "a third unit is refused");
/// assert_eq!((work.spent(), work.left(), work.is_spent()), (2, 0, true));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Work {
    budget: u32,
    spent: u32,
}

impl Work {
    /// A budget of `budget` units, none spent.
    pub const fn new(budget: u32) -> Self {
        Work { budget, spent: 0 }
    }

    /// Spends one unit; `false` (and nothing spent) when none is left.
    #[inline]
    pub fn take(&mut self) -> bool {
        if self.spent < self.budget {
            self.spent += 1;
            true
        } else {
            false
        }
    }

    /// Units spent so far.
    pub const fn spent(&self) -> u32 {
        self.spent
    }

    /// Units spent since the count was `before` (an earlier [`Work::spent`]).
    ///
    /// ```
    /// # use tendon_core::equilibrium::Work;
    /// let mut work = Work::new(10);
    /// work.take();
    /// let before = work.spent();
    /// work.take();
    /// work.take();
    /// assert_eq!(work.since(before), 2);
    /// ```
    pub const fn since(&self, before: u32) -> u32 {
        self.spent.saturating_sub(before)
    }

    /// Units left.
    pub const fn left(&self) -> u32 {
        self.budget.saturating_sub(self.spent)
    }

    /// No unit is left.
    pub const fn is_spent(&self) -> bool {
        self.spent >= self.budget
    }
}

#[cfg(test)]
mod tests {
    use super::Work;

    #[test]
    fn units_are_taken_until_the_budget_is_spent_and_counted_since_a_mark() {
        let mut work = Work::new(3);
        assert_eq!((work.spent(), work.left(), work.is_spent()), (0, 3, false));
        assert!(work.take());
        let mark = work.spent();
        assert!(work.take() && work.take());
        assert_eq!(
            (work.since(mark), work.left(), work.is_spent()),
            (2, 0, true)
        );
        assert!(!work.take());
        assert_eq!((work.spent(), work.since(0), work.since(9)), (3, 3, 0));
    }
}
