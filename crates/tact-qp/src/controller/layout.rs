/// Pattern of a level's rows: rows ..row0 kept-optimum rows (dense over u); then the box (2n,
/// diagonal), the level-1 rows (2n + 1, dense over u), the safety row (dense over u, and the
/// slack column n when `slack`), and with `slack` the row s ≥ 0.
pub(super) fn level_nn_mask(n: usize, row0: usize, slack: bool) -> impl Fn(usize, usize) -> bool {
    move |i, j| {
        if i < row0 {
            return j < n; // kept-optimum rows (dense)
        }
        let k = i - row0;
        if k < 2 * n {
            k % n == j
        } else if k < 4 * n + 1 {
            j < n
        } else if k == 4 * n + 1 {
            j < n || (slack && j == n)
        } else {
            j == n
        }
    }
}
