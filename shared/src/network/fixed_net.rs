//! The fixed-point network that ships (Eq. 4 with τ = 1, docs/method.md §4.2).

use super::error::{Layer, NetworkError, check_len, check_shift};
use super::tanh::tanh_act;
use super::{MAX_HIDDEN, MAX_INPUTS, MAX_OUTPUTS, QuantWeights, Topology};
use crate::fixed::{ACT_FRAC_BITS, ACT_ONE};

/// Weights per packed group: a packed row is a whole number of groups, so the dot product
/// runs without a remainder loop; one group is four `SMLALD`s on Cortex-M4.
pub const PACK_LANES: usize = 8;
/// Length of an activation buffer: `[hidden | 1.0 | inputs | padding]` at the maxima.
const MAX_ACTS: usize = round_up(MAX_HIDDEN + 1 + MAX_INPUTS);
/// Length of the layered wirings' input buffer: `[inputs | 1.0 | padding]` at the maxima.
const MAX_INS: usize = round_up(MAX_INPUTS + 1);
/// The most groups a packed row has (a hidden row at the maxima): what a [`PackedLayer`]
/// kernel must handle.
pub const MAX_ROW_GROUPS: usize = MAX_ACTS / PACK_LANES;

const fn round_up(len: usize) -> usize {
    len.div_ceil(PACK_LANES) * PACK_LANES
}

/// The recurrent state of a network, kept apart from its weights so that a caller (the
/// firmware) can own both and step without rebuilding anything.
///
/// Two activation buffers of layout `[hidden | 1.0 | inputs | padding]` take turns: a step's
/// hidden layer reads one (the previous hidden states, the bias input, this step's inputs)
/// and writes the new hidden states into the other, which the output layer then reads
/// (new hidden states, bias input; its remaining entries meet zero weights). No state is
/// copied. The layered wirings ([`Wiring::Layered`](super::Wiring::Layered), [`Wiring::LayeredBias`](super::Wiring::LayeredBias)) have no
/// hidden-to-hidden weights: their hidden layer reads a third buffer `[inputs | 1.0 |
/// padding]` instead, so that its packed rows start at a group boundary and span one or two
/// groups rather than the hidden states' five. 2 · 160 + 32 + 32 bytes whatever the
/// topology.
///
/// `repr(C, align(4))`: all three buffers start on a word boundary (offsets 0, 160 and
/// 320), so a [`PackedLayer`] kernel may read them with word loads (Cortex-M4's `LDM` needs
/// that).
#[derive(Clone, Debug, PartialEq, Eq)]
#[repr(C, align(4))]
pub struct NetState {
    acts: [[i16; MAX_ACTS]; 2],
    /// The layered wirings' hidden-layer input: `[inputs | 1.0 | 0..]`.
    ins: [i16; MAX_INS],
    /// Which buffer holds the current hidden states (0 or 1).
    current: usize,
    outputs: [i16; MAX_OUTPUTS],
}

impl Default for NetState {
    fn default() -> Self {
        NetState {
            acts: [[0; MAX_ACTS]; 2],
            ins: [0; MAX_INS],
            current: 0,
            outputs: [0; MAX_OUTPUTS],
        }
    }
}

impl NetState {
    /// At rest: every hidden and output state 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// The current `(hidden, outputs)` states of a network of shape `topology`.
    pub fn get(&self, topology: Topology) -> (&[i16], &[i16]) {
        let (h, o) = (
            usize::from(topology.hidden).min(MAX_HIDDEN),
            usize::from(topology.outputs).min(MAX_OUTPUTS),
        );
        let hidden = self.acts.get(self.current & 1).map_or(&[][..], |b| &b[..h]);
        (hidden, &self.outputs[..o])
    }

    /// Overwrites both states (any Q2.14 value is accepted, even outside tanh's range).
    pub fn set(
        &mut self,
        topology: Topology,
        hidden: &[i16],
        outputs: &[i16],
    ) -> Result<(), NetworkError> {
        let (h, o) = (usize::from(topology.hidden), usize::from(topology.outputs));
        if hidden.len() != h || outputs.len() != o || h > MAX_HIDDEN || o > MAX_OUTPUTS {
            return Err(NetworkError::StateLengthMismatch {
                hidden: h,
                outputs: o,
            });
        }
        let current = self.current & 1;
        self.acts[current][..h].copy_from_slice(hidden);
        self.outputs[..o].copy_from_slice(outputs);
        Ok(())
    }
}

/// Where a layer's row weights come from: the model file's LE bytes or a packed copy.
trait Rows {
    /// Calls `each` with the exact sum `Σ w·a` of every row of `layer` in order, over the
    /// activation buffer `acts` (for the hidden layer `[hidden | 1.0 | inputs | ..]` with
    /// the full wiring, `[inputs | 1.0 | ..]` with a layered one; `[hidden | 1.0 | ..]` for
    /// the output layer).
    fn for_each_sum(&self, layer: Layer, acts: &[i16], each: impl FnMut(i64));

    /// One layer of neurons: `out[i] = neuron(sum_i, prev[i], shift)` for its rows in
    /// order (as many as `prev` and `out` hold).
    #[inline]
    fn neurons(&self, layer: Layer, acts: &[i16], shift: u8, prev: &[i16], out: &mut [i16]) {
        let mut targets = out.iter_mut().zip(prev);
        self.for_each_sum(layer, acts, |sum| {
            if let Some((new, &previous)) = targets.next() {
                *new = neuron(sum, previous, shift);
            }
        });
    }
}

/// Rows as the model file stores them: LE `i16`, in the layouts of [`Wiring`](super::Wiring).
struct FileRows<'a> {
    topology: Topology,
    hidden: &'a [u8],
    output: &'a [u8],
}

impl Rows for FileRows<'_> {
    fn for_each_sum(&self, layer: Layer, acts: &[i16], mut each: impl FnMut(i64)) {
        let t = self.topology;
        let (n_in, n_h) = (usize::from(t.inputs), usize::from(t.hidden));
        let (a_hidden, rest) = acts.split_at(acts.len().min(n_h));
        let (a_bias, a_in) = rest.split_at(rest.len().min(1));
        match layer {
            Layer::Hidden if !t.wiring.hidden_recurrence() => {
                // `[inputs, (bias)]` over `[inputs | 1.0 | ..]`.
                for row in self.hidden.chunks_exact(2 * t.hidden_row_len()) {
                    each(dot_le(row, acts));
                }
            }
            Layer::Hidden => {
                for row in self.hidden.chunks_exact(2 * t.hidden_row_len()) {
                    let (w_in, rest) = row.split_at(2 * n_in);
                    let (w_hidden, w_bias) = rest.split_at(2 * n_h);
                    each(dot_le(w_in, a_in) + dot_le(w_hidden, a_hidden) + dot_le(w_bias, a_bias));
                }
            }
            Layer::Output => {
                for row in self.output.chunks_exact(2 * t.output_row_len()) {
                    each(dot_le(row, acts));
                }
            }
        }
    }
}

/// `Σ q·a` over LE i16 weight bytes, exact (see [`neuron`] for the bound).
#[inline]
fn dot_le(weights: &[u8], activations: &[i16]) -> i64 {
    let (pairs, _) = weights.as_chunks::<2>();
    let mut sum = 0i64;
    for (pair, &a) in pairs.iter().zip(activations) {
        sum += i64::from(i32::from(i16::from_le_bytes(*pair)) * i32::from(a));
    }
    sum
}

/// One layer of a packed step, the inner loop of [`PackedNet::step_with`]: a target may
/// run it with a faster kernel of its own (the firmware's Cortex-M4 one) that writes the
/// same bits; [`PortableLayer`] is this crate's, which [`PackedNet::step`] uses.
pub trait PackedLayer {
    /// For every row `i` of `rows.chunks_exact(groups)` with `i < prev.len()` and
    /// `i < out.len()`, in order: `out[i] = tanh(prev[i] + Σ w·a)`, exactly as
    /// [`PortableLayer`] computes it (`shift` is the layer's weight shift, the row sum runs
    /// over the groups the row and `acts` both have). The step passes `1 ≤ groups ≤`
    /// [`MAX_ROW_GROUPS`], `acts` `groups` long (shorter only for a topology no model can
    /// have), `prev` and `out` as long as the layer and a validated shift.
    fn layer(
        &self,
        rows: &[[i16; PACK_LANES]],
        groups: usize,
        acts: &[[i16; PACK_LANES]],
        shift: u8,
        prev: &[i16],
        out: &mut [i16],
    );
}

/// The layer in portable Rust: [`dot_packed`] per row, then the neuron (own state at the
/// sum's scale, tanh).
#[derive(Clone, Copy, Debug, Default)]
pub struct PortableLayer;

impl PackedLayer for PortableLayer {
    #[inline]
    fn layer(
        &self,
        rows: &[[i16; PACK_LANES]],
        groups: usize,
        acts: &[[i16; PACK_LANES]],
        shift: u8,
        prev: &[i16],
        out: &mut [i16],
    ) {
        if groups == 0 {
            return;
        }
        for ((row, new), &previous) in rows.chunks_exact(groups).zip(out).zip(prev) {
            *new = neuron(dot_packed(row, acts), previous, shift);
        }
    }
}

/// Rows in the packed layout ([`PackedNet`]): each a whole number of groups.
struct PackedRows<'a, K> {
    kernel: &'a K,
    hidden: &'a [[i16; PACK_LANES]],
    output: &'a [[i16; PACK_LANES]],
    hidden_groups: usize,
    output_groups: usize,
}

impl<K: PackedLayer> PackedRows<'_, K> {
    /// A layer's rows, group count and its activations as groups.
    #[inline]
    fn layer<'b>(
        &self,
        layer: Layer,
        acts: &'b [i16],
    ) -> (&[[i16; PACK_LANES]], usize, &'b [[i16; PACK_LANES]]) {
        let (rows, groups) = match layer {
            Layer::Hidden => (self.hidden, self.hidden_groups),
            Layer::Output => (self.output, self.output_groups),
        };
        let (acts, _) = acts.as_chunks::<PACK_LANES>();
        // Validated topologies fit the buffers; `get` keeps anything else panic-free.
        (rows, groups, acts.get(..groups).unwrap_or_default())
    }
}

impl<K: PackedLayer> Rows for PackedRows<'_, K> {
    #[inline]
    fn for_each_sum(&self, layer: Layer, acts: &[i16], mut each: impl FnMut(i64)) {
        let (rows, groups, acts) = self.layer(layer, acts);
        if groups == 0 {
            return;
        }
        for row in rows.chunks_exact(groups) {
            each(dot_packed(row, acts));
        }
    }

    #[inline]
    fn neurons(&self, layer: Layer, acts: &[i16], shift: u8, prev: &[i16], out: &mut [i16]) {
        let (rows, groups, acts) = self.layer(layer, acts);
        self.kernel.layer(rows, groups, acts, shift, prev, out);
    }
}

/// `Σ q·a` over packed groups, exact (over the shorter of the two).
///
/// Speed (Cortex-M4, measured by `cargo xtask fw bench`): LLVM's ARM "parallel DSP" pass
/// turns each pair of adjacent `i16 × i16 → i64` terms into one 32-bit load of each operand
/// and one `SMLALD` (two exact MACs into the 64-bit sum). It gives up on a basic block with
/// more than 16 such loads (one group of 8 has exactly 16), and the loop unroller would make
/// bigger blocks, so on ARM the empty `black_box` (an empty inline-asm statement: no
/// instruction) keeps the loop from being unrolled. Measured (fw bench): ≈ 15 instructions
/// per 8 weights instead of 8 `LDRSH` pairs + 8 `SMLALBB` + the loop.
#[inline]
pub fn dot_packed(weights: &[[i16; PACK_LANES]], acts: &[[i16; PACK_LANES]]) -> i64 {
    let mut sum = 0i64;
    for (w, a) in weights.iter().zip(acts) {
        #[cfg(target_arch = "arm")]
        core::hint::black_box(());
        for k in 0..PACK_LANES {
            sum += i64::from(i32::from(w[k]) * i32::from(a[k]));
        }
    }
    sum
}

/// One tick of Eq. 4 over any row storage: see [`NetState`] for the buffers.
///
/// `inputs` writes this step's inputs into the `t.inputs` slots it is given (all of them:
/// they hold older values).
fn step_rows<'s, R: Rows>(
    t: Topology,
    shifts: (u8, u8),
    rows: &R,
    state: &'s mut NetState,
    inputs: impl FnOnce(&mut [i16]),
) -> &'s [i16] {
    let (n_in, n_h, n_o) = (
        usize::from(t.inputs),
        usize::from(t.hidden),
        usize::from(t.outputs),
    );
    let (hidden_shift, output_shift) = shifts;
    // Validated topologies fit the buffers; `get` keeps anything else panic-free.
    let (first, second) = state.acts.split_at_mut(1);
    let (read, write) = if state.current & 1 == 0 {
        (&mut first[0], &mut second[0])
    } else {
        (&mut second[0], &mut first[0])
    };
    if let Some(bias) = read.get_mut(n_h) {
        *bias = ACT_ONE;
    }
    if let Some(bias) = write.get_mut(n_h) {
        *bias = ACT_ONE;
    }
    // Hidden neurons read the previous hidden states and this step's inputs (`read`), or,
    // layered, this step's inputs only (`ins`); they write the new states into `write`.
    let hidden_acts: &[i16] = if t.wiring.hidden_recurrence() {
        inputs(read.get_mut(n_h + 1..n_h + 1 + n_in).unwrap_or_default());
        &*read
    } else {
        let ins = &mut state.ins;
        inputs(ins.get_mut(..n_in).unwrap_or_default());
        if let Some(bias) = ins.get_mut(n_in) {
            *bias = ACT_ONE;
        }
        &*ins
    };
    let (previous, new) = (read.get(..n_h), write.get_mut(..n_h));
    rows.neurons(
        Layer::Hidden,
        hidden_acts,
        hidden_shift,
        previous.unwrap_or_default(),
        new.unwrap_or_default(),
    );
    // Output neurons read this step's hidden states and their own previous states.
    let previous = state.outputs;
    let outputs = state.outputs.get_mut(..n_o).unwrap_or_default();
    rows.neurons(Layer::Output, &*write, output_shift, &previous, outputs);
    state.current ^= 1;
    &state.outputs[..n_o.min(MAX_OUTPUTS)]
}

/// The inputs' length check of the steps that take `inputs` as a slice, and the copy.
fn check_inputs(t: Topology, inputs: &[i16]) -> Result<impl FnOnce(&mut [i16]) + '_, NetworkError> {
    let n_in = usize::from(t.inputs);
    if inputs.len() != n_in {
        return Err(NetworkError::InputLengthMismatch {
            expected: n_in,
            actual: inputs.len(),
        });
    }
    Ok(move |slots: &mut [i16]| {
        if slots.len() == inputs.len() {
            slots.copy_from_slice(inputs);
        }
    })
}

/// `tanh(y(t-1) + Σ w·a)` for one neuron from its exact row sum (bias included: its input
/// is 1.0).
///
/// The sum is exact in i64 at scale `2^-(14 + shift)`, so any summation order (e.g. a
/// packed `SMLALD` loop on Cortex-M) gives the same bits. Bound: a product is at most
/// `2^15 · 2^15 = 2^30`, a row has at most `MAX_INPUTS + MAX_HIDDEN + 1 = 78 < 2^7`
/// terms, so `|Σ| < 2^37`; the own state aligned to the scale is at most
/// `2^15 · 2^24 = 2^39`. Hence `|acc| < 2^40`: i64 cannot overflow (an i32 could:
/// 78 · 2^30 > 2^31), and neither can the i32 product.
#[inline]
fn neuron(sum: i64, previous: i16, shift: u8) -> i16 {
    // `previous · 2^shift` as a 32 × 32 → 64-bit multiply-accumulate (one `SMLAL` on
    // Cortex-M4, against a dozen instructions for a variable 64-bit shift); shift ≤ 24, so
    // `1 << shift` fits i32, and the product equals `previous << shift` exactly.
    let scale = 1i32 << (shift & 31);
    let acc = sum + i64::from(i32::from(previous)) * i64::from(scale);
    tanh_act(acc, ACT_FRAC_BITS + u32::from(shift))
}

/// A validated network shape and shifts for weights in the packed layout, which
/// [`PackedNet::pack`] writes from a model's [`QuantWeights`]: per hidden row
/// `[hidden(t-1).., bias, inputs.., 0..]` (full wiring) or `[inputs.., (bias), 0..]`
/// (layered), per output row `[hidden(t).., (bias), 0..]`, each zero-padded to a multiple
/// of [`PACK_LANES`] (the order of the activation buffers, see [`NetState`]). Same weights, same exact sums: a packed step equals [`NetworkQ::step`]
/// bit for bit (tested).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PackedNet {
    topology: Topology,
    hidden_shift: u8,
    output_shift: u8,
}

impl PackedNet {
    /// Groups of [`PACK_LANES`] weights the packed layout of `topology` takes.
    pub const fn groups(topology: Topology) -> usize {
        let (h, o) = Self::row_groups(topology);
        topology.hidden as usize * h + topology.outputs as usize * o
    }

    const fn row_groups(t: Topology) -> (usize, usize) {
        (
            round_up(t.hidden_row_len()) / PACK_LANES,
            round_up(t.output_row_len()) / PACK_LANES,
        )
    }

    /// Checks `weights` as [`NetworkQ::new`] does and writes them packed into the first
    /// [`PackedNet::groups`] groups of `out` (an error if `out` is shorter).
    pub fn pack(
        topology: Topology,
        weights: QuantWeights<'_>,
        out: &mut [[i16; PACK_LANES]],
    ) -> Result<PackedNet, NetworkError> {
        let net = NetworkQ::new(topology, weights)?;
        let groups = Self::groups(topology);
        check_len(groups, out.len().min(groups))?;
        let flat = out.as_flattened_mut();
        flat[..groups * PACK_LANES].fill(0);
        let (n_in, n_h) = (usize::from(topology.inputs), usize::from(topology.hidden));
        let (hg, og) = Self::row_groups(topology);
        let (hidden_out, output_out) =
            flat.split_at_mut(usize::from(topology.hidden) * hg * PACK_LANES);
        let word = |pair: &[u8; 2]| i16::from_le_bytes(*pair);
        let (hidden_in, _) = net.hidden_weights.as_chunks::<2>();
        for (src, dst) in hidden_in
            .chunks_exact(topology.hidden_row_len())
            .zip(hidden_out.chunks_exact_mut(hg * PACK_LANES))
        {
            // Full: the file's `[inputs, hidden, bias]` in the buffer's order `[hidden, bias,
            // inputs]`; layered: the file's order is already the buffer's.
            let (w_in, w_rest) = if topology.wiring.hidden_recurrence() {
                src.split_at(n_in)
            } else {
                (&[][..], src)
            };
            for (d, s) in dst.iter_mut().zip(w_rest.iter().chain(w_in)) {
                *d = word(s);
            }
            debug_assert!(!topology.wiring.hidden_recurrence() || w_rest.len() == n_h + 1);
        }
        let (output_in, _) = net.output_weights.as_chunks::<2>();
        for (src, dst) in output_in
            .chunks_exact(topology.output_row_len())
            .zip(output_out.chunks_exact_mut(og * PACK_LANES))
        {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = word(s);
            }
        }
        Ok(PackedNet {
            topology,
            hidden_shift: net.hidden_shift,
            output_shift: net.output_shift,
        })
    }

    /// The validated shape the weights were packed for.
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// One tick on `weights` (what [`PackedNet::pack`] wrote, at least
    /// [`PackedNet::groups`] long) and `state`; `inputs` as for [`NetworkQ::step`].
    /// Returns the new output states.
    #[inline]
    pub fn step<'s>(
        &self,
        weights: &[[i16; PACK_LANES]],
        state: &'s mut NetState,
        inputs: &[i16],
    ) -> Result<&'s [i16], NetworkError> {
        self.step_with(&PortableLayer, weights, state, inputs)
    }

    /// [`PackedNet::step`] with the layers computed by `kernel` (same bits for any kernel
    /// that keeps [`PackedLayer`]'s contract).
    #[inline]
    pub fn step_with<'s, K: PackedLayer>(
        &self,
        kernel: &K,
        weights: &[[i16; PACK_LANES]],
        state: &'s mut NetState,
        inputs: &[i16],
    ) -> Result<&'s [i16], NetworkError> {
        let rows = self.rows(kernel, weights)?;
        let inputs = check_inputs(self.topology, inputs)?;
        let shifts = (self.hidden_shift, self.output_shift);
        Ok(step_rows(self.topology, shifts, &rows, state, inputs))
    }

    /// [`PackedNet::step_with`] with the inputs written in place: `inputs` gets this step's
    /// `topology.inputs` input slots and must write every one (they hold older values);
    /// saves copying them on a caller that builds them anyway.
    #[inline]
    pub fn step_with_inputs<'s, K: PackedLayer>(
        &self,
        kernel: &K,
        weights: &[[i16; PACK_LANES]],
        state: &'s mut NetState,
        inputs: impl FnOnce(&mut [i16]),
    ) -> Result<&'s [i16], NetworkError> {
        let rows = self.rows(kernel, weights)?;
        let shifts = (self.hidden_shift, self.output_shift);
        Ok(step_rows(self.topology, shifts, &rows, state, inputs))
    }

    /// The layers of `weights`, checked to hold [`PackedNet::groups`].
    #[inline]
    fn rows<'w, K>(
        &self,
        kernel: &'w K,
        weights: &'w [[i16; PACK_LANES]],
    ) -> Result<PackedRows<'w, K>, NetworkError> {
        let t = self.topology;
        let groups = Self::groups(t);
        let weights = weights
            .get(..groups)
            .ok_or(NetworkError::WeightLengthMismatch {
                expected: groups * PACK_LANES,
                actual: weights.len() * PACK_LANES,
            })?;
        let (hg, og) = Self::row_groups(t);
        let (hidden, output) = weights.split_at(usize::from(t.hidden) * hg);
        Ok(PackedRows {
            kernel,
            hidden,
            output,
            hidden_groups: hg,
            output_groups: og,
        })
    }
}

/// The recurrent controller in fixed point. States and inputs are Q2.14; weights stay
/// borrowed (flash on the MCU) in the model file's layout; the state is a [`NetState`].
/// For the fastest step on Cortex-M, copy the weights into the packed layout
/// ([`PackedNet`]); both give the same bits.
#[derive(Clone, Debug)]
pub struct NetworkQ<'a> {
    topology: Topology,
    hidden_shift: u8,
    output_shift: u8,
    hidden_weights: &'a [u8],
    output_weights: &'a [u8],
    state: NetState,
}

impl<'a> NetworkQ<'a> {
    /// A network at rest (all states 0) after checking the topology against the maxima,
    /// both shifts against [`super::MAX_WEIGHT_SHIFT`] and the byte length against
    /// `2 · param_count`.
    pub fn new(topology: Topology, weights: QuantWeights<'a>) -> Result<Self, NetworkError> {
        topology.check()?;
        check_shift(Layer::Hidden, weights.hidden_shift)?;
        check_shift(Layer::Output, weights.output_shift)?;
        check_len(2 * topology.param_count(), weights.bytes.len())?;
        let (hidden_weights, output_weights) = weights
            .bytes
            .split_at_checked(2 * topology.hidden_weight_count())
            .ok_or(NetworkError::WeightLengthMismatch {
                expected: 2 * topology.param_count(),
                actual: weights.bytes.len(),
            })?;
        Ok(NetworkQ {
            topology,
            hidden_shift: weights.hidden_shift,
            output_shift: weights.output_shift,
            hidden_weights,
            output_weights,
            state: NetState::new(),
        })
    }

    /// The validated shape of the network.
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// Back to rest: every hidden and output state 0.
    pub fn reset(&mut self) {
        self.state = NetState::new();
    }

    /// The current `(hidden, outputs)` states, `topology.hidden` and `topology.outputs` long.
    pub fn state(&self) -> (&[i16], &[i16]) {
        self.state.get(self.topology)
    }

    /// The current output states (the last step's result).
    pub fn outputs(&self) -> &[i16] {
        self.state.get(self.topology).1
    }

    /// Overwrites both states (any Q2.14 value is accepted, even outside tanh's range).
    pub fn set_state(&mut self, hidden: &[i16], outputs: &[i16]) -> Result<(), NetworkError> {
        self.state.set(self.topology, hidden, outputs)
    }

    /// One tick: `inputs` are the EMG features then the touch bits (0 or 16384), Q2.14.
    /// Returns the new output states.
    pub fn step(&mut self, inputs: &[i16]) -> Result<&[i16], NetworkError> {
        let rows = FileRows {
            topology: self.topology,
            hidden: self.hidden_weights,
            output: self.output_weights,
        };
        let inputs = check_inputs(self.topology, inputs)?;
        let shifts = (self.hidden_shift, self.output_shift);
        Ok(step_rows(
            self.topology,
            shifts,
            &rows,
            &mut self.state,
            inputs,
        ))
    }
}
