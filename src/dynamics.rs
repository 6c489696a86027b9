//! The one-step model of the arm that action selection and planning act on ([Paper] Eq. 1).
//!
//! `dS = F(S, A)`: given the state `S = [q, qdot]` (length `state_dim`) and the action `A`
//! (length `action_dim`), predict the change of state over one control period. The learned
//! [`crate::model::ForwardModel`] implements it; tests implement it with closed-form systems.
//!
//! All methods write into caller-provided slices so the hot loops of action selection and RRT*
//! allocate nothing.

/// A one-step dynamics model `dS = F(S, A)` with a predictive variance.
pub trait Dynamics: Sync {
    /// Length of the state `S` (and of the output `dS`).
    fn state_dim(&self) -> usize;
    /// Length of the action `A`.
    fn action_dim(&self) -> usize;
    /// Predicted mean of `dS` at `(s, a)`; `mean.len() == state_dim()`.
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]);
    /// Predicted mean of `dS` and its Jacobian with respect to the action, row-major
    /// `state_dim x action_dim`: `jac[i * action_dim + j] = dF_i / da_j`.
    fn predict_mean_action_jacobian(&self, s: &[f64], a: &[f64], mean: &mut [f64], jac: &mut [f64]);
    /// Predicted mean of `dS` and the predictive variance of each output (`var[i] >= 0`).
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]);

    /// Predicted mean and variance of `dS` with their action Jacobians (both row-major
    /// `state_dim x action_dim`): what the expected cost of action selection needs
    /// ([`crate::control::CostKind::Expected`]). The default takes the mean and its Jacobian from
    /// [`Dynamics::predict_mean_action_jacobian`], the variance from [`Dynamics::predict_mean_var`]
    /// and its Jacobian by central differences of it (`2 action_dim` more calls); a model with
    /// an exact variance gradient, or none, overrides it.
    fn predict_mean_var_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        self.predict_mean_action_jacobian(s, a, mean, jac);
        let (ns, na) = (self.state_dim(), a.len());
        let mut m = vec![0.0; ns];
        self.predict_mean_var(s, a, &mut m, var);
        let (mut ap, mut vp, mut vm) = (a.to_vec(), vec![0.0; ns], vec![0.0; ns]);
        for j in 0..na {
            let h = 1e-6 * (1.0 + a[j].abs());
            ap[j] = a[j] + h;
            self.predict_mean_var(s, &ap, &mut m, &mut vp);
            ap[j] = a[j] - h;
            self.predict_mean_var(s, &ap, &mut m, &mut vm);
            ap[j] = a[j];
            for i in 0..ns {
                var_jac[i * na + j] = (vp[i] - vm[i]) / (2.0 * h);
            }
        }
    }

    /// The model with the state fixed at `s`, as a function of the action: what action selection
    /// evaluates some fifty times per state. The default forwards to
    /// [`Dynamics::predict_mean_action_jacobian`]; a model overrides it to compute once what does
    /// not depend on the action (the learned model: the state's factor of every kernel value).
    fn at_state<'a>(&'a self, s: &'a [f64]) -> Box<dyn ActionResponse + 'a> {
        Box::new(AtState { model: self, s })
    }
}

/// `A -> F(S, A)` at one fixed state `S` (see [`Dynamics::at_state`]).
pub trait ActionResponse: Sync {
    /// Predicted mean of `dS` and its action Jacobian (row-major `state_dim x action_dim`), as
    /// [`Dynamics::predict_mean_action_jacobian`] at the fixed state.
    fn mean_jacobian(&self, a: &[f64], mean: &mut [f64], jac: &mut [f64]);
    /// The predicted mean of `dS` alone. The default computes the Jacobian too and drops it; a
    /// response whose Jacobian costs more than its mean overrides it.
    fn mean(&self, a: &[f64], mean: &mut [f64]) {
        let mut jac = vec![0.0; mean.len() * a.len()];
        self.mean_jacobian(a, mean, &mut jac);
    }
    /// The predicted mean and variance of `dS` with their action Jacobians, as
    /// [`Dynamics::predict_mean_var_action_jacobian`] at the fixed state.
    fn mean_var_jacobian(
        &self,
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    );
}

impl<T: ActionResponse + ?Sized> ActionResponse for &T {
    fn mean_jacobian(&self, a: &[f64], mean: &mut [f64], jac: &mut [f64]) {
        (**self).mean_jacobian(a, mean, jac)
    }
    fn mean(&self, a: &[f64], mean: &mut [f64]) {
        (**self).mean(a, mean)
    }
    fn mean_var_jacobian(
        &self,
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        (**self).mean_var_jacobian(a, mean, var, jac, var_jac)
    }
}

/// The default [`ActionResponse`]: the model and the state.
pub(crate) struct AtState<'a, D: ?Sized> {
    pub(crate) model: &'a D,
    pub(crate) s: &'a [f64],
}

impl<D: Dynamics + ?Sized> ActionResponse for AtState<'_, D> {
    fn mean_jacobian(&self, a: &[f64], mean: &mut [f64], jac: &mut [f64]) {
        self.model
            .predict_mean_action_jacobian(self.s, a, mean, jac)
    }
    fn mean(&self, a: &[f64], mean: &mut [f64]) {
        self.model.predict_mean(self.s, a, mean)
    }
    fn mean_var_jacobian(
        &self,
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        self.model
            .predict_mean_var_action_jacobian(self.s, a, mean, var, jac, var_jac)
    }
}
