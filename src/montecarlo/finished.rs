//! Finished statistics of a study: the [`Report`] and its [`Series`], the
//! data that [`super::report`] computes and writes and `figures.rs`
//! draws (apart from both, so that neither file needs the other's items
//! to name them). Re-exported by [`super::report`].

crate::fields::named_fields! {
    /// Statistics of one quantity over time (or a single value for summaries).
    #[derive(Debug, Clone, PartialEq)]
    pub struct Series {
        /// Name.
        pub name: String,
        /// Valid values per point.
        pub count: Vec<u64>,
        /// `quantiles[q][point]`.
        pub quantiles: Vec<Vec<f64>>,
        /// Histogram bin width per point (the quantile error bound).
        pub bin_width: Vec<f64>,
    }
    /// The moments per point by name, in this order (the order of the
    /// `montecarlo.npz` arrays and the `stats.csv` columns).
    moments, moments_mut, MOMENTS: Vec<f64> {
        /// Mean per point.
        mean,
        /// Sample standard deviation per point.
        sd,
        /// Minimum.
        min,
        /// Maximum.
        max,
    }
}

/// Finished statistics.
#[derive(Debug, Clone)]
pub struct Report {
    /// Record times \[s\].
    pub times: Vec<f64>,
    /// Quantile levels.
    pub levels: Vec<f64>,
    /// One series per recorded channel.
    pub channels: Vec<Series>,
    /// One single-point series per summary.
    pub summaries: Vec<Series>,
    /// Sampled parameter names.
    pub params: Vec<String>,
    /// `src[s][p]`.
    pub src: Vec<Vec<f64>>,
    /// `spearman[s][p]`.
    pub spearman: Vec<Vec<f64>>,
    /// Sobol' indices (a `[montecarlo.sobol]` study).
    pub sobol: Option<super::saltelli::SobolReport>,
}
