//! Affine matrix expressions $E(x) = C + \sum_k x_k M_k$ in the decision variables.
//!
//! Coefficients are kept as sparse triplets `(variable, row, column, value)`, so a product with
//! a constant matrix costs in proportion to the non-zeros, and a symmetric variable of size $n$
//! contributes $n^2$ triplets, not $n(n+1)/2$ dense matrices.

use nalgebra::DMatrix;

use super::LmiError;

/// One coefficient: $E_{\text{row},\text{col}} \mathrel{+}= \text{coef}\cdot x_{\text{var}}$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Term {
    pub var: usize,
    pub row: usize,
    pub col: usize,
    pub coef: f64,
}

/// An affine matrix expression in the decision variables of a [`super::Problem`].
#[derive(Debug, Clone, PartialEq)]
pub struct AffExpr {
    pub(crate) constant: DMatrix<f64>,
    pub(crate) terms: Vec<Term>,
}

fn dims_match(op: &'static str, a: (usize, usize), b: (usize, usize)) -> Result<(), LmiError> {
    if a == b {
        Ok(())
    } else {
        Err(LmiError::Dimension {
            op,
            left: a,
            right: b,
        })
    }
}

impl AffExpr {
    /// The constant expression $C$.
    pub fn constant(c: DMatrix<f64>) -> Self {
        Self {
            constant: c,
            terms: Vec::new(),
        }
    }

    /// The zero expression of a given shape.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self::constant(DMatrix::zeros(rows, cols))
    }

    /// Shape `(rows, cols)`.
    pub fn shape(&self) -> (usize, usize) {
        self.constant.shape()
    }

    /// $E + F$.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for expressions of different shapes.
    pub fn add(&self, other: &AffExpr) -> Result<AffExpr, LmiError> {
        dims_match("add", self.shape(), other.shape())?;
        let mut terms = self.terms.clone();
        terms.extend_from_slice(&other.terms);
        Ok(Self {
            constant: &self.constant + &other.constant,
            terms,
        })
    }

    /// $E - F$.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for expressions of different shapes.
    pub fn sub(&self, other: &AffExpr) -> Result<AffExpr, LmiError> {
        self.add(&other.scale(-1.0))
    }

    /// $E + C$ for a constant matrix $C$.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for a constant of another shape.
    pub fn add_constant(&self, c: &DMatrix<f64>) -> Result<AffExpr, LmiError> {
        dims_match("add_constant", self.shape(), c.shape())?;
        Ok(Self {
            constant: &self.constant + c,
            terms: self.terms.clone(),
        })
    }

    /// $\alpha E$.
    pub fn scale(&self, alpha: f64) -> AffExpr {
        Self {
            constant: &self.constant * alpha,
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    coef: t.coef * alpha,
                    ..*t
                })
                .collect(),
        }
    }

    /// $E^\top$.
    pub fn transpose(&self) -> AffExpr {
        Self {
            constant: self.constant.transpose(),
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    row: t.col,
                    col: t.row,
                    ..*t
                })
                .collect(),
        }
    }

    /// $L E$ for a constant $L$.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] when the column count of `l` is not the row count of the expression.
    pub fn lmul(&self, l: &DMatrix<f64>) -> Result<AffExpr, LmiError> {
        if l.ncols() != self.shape().0 {
            return Err(LmiError::Dimension {
                op: "lmul",
                left: l.shape(),
                right: self.shape(),
            });
        }
        let mut terms = Vec::with_capacity(self.terms.len() * l.nrows());
        for t in &self.terms {
            for a in 0..l.nrows() {
                let v = l[(a, t.row)];
                if v != 0.0 {
                    terms.push(Term {
                        var: t.var,
                        row: a,
                        col: t.col,
                        coef: v * t.coef,
                    });
                }
            }
        }
        Ok(Self {
            constant: l * &self.constant,
            terms,
        })
    }

    /// $E R$ for a constant $R$.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] when the row count of `r` is not the column count of the expression.
    pub fn rmul(&self, r: &DMatrix<f64>) -> Result<AffExpr, LmiError> {
        if self.shape().1 != r.nrows() {
            return Err(LmiError::Dimension {
                op: "rmul",
                left: self.shape(),
                right: r.shape(),
            });
        }
        let mut terms = Vec::with_capacity(self.terms.len() * r.ncols());
        for t in &self.terms {
            for b in 0..r.ncols() {
                let v = r[(t.col, b)];
                if v != 0.0 {
                    terms.push(Term {
                        var: t.var,
                        row: t.row,
                        col: b,
                        coef: t.coef * v,
                    });
                }
            }
        }
        Ok(Self {
            constant: &self.constant * r,
            terms,
        })
    }

    /// $E + E^\top$ (the "He" operator of LMI texts).
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for a non-square expression.
    pub fn he(&self) -> Result<AffExpr, LmiError> {
        self.add(&self.transpose())
    }

    /// Block matrix of expressions, given by rows of blocks. Every block of a block-row must
    /// have the same number of rows, every block-column the same number of columns.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for blocks whose heights in a block row or widths in a block column
    /// differ, or no blocks.
    pub fn block(rows: &[Vec<AffExpr>]) -> Result<AffExpr, LmiError> {
        if rows.is_empty() || rows[0].is_empty() {
            return Err(LmiError::Dimension {
                op: "block",
                left: (0, 0),
                right: (0, 0),
            });
        }
        let ncb = rows[0].len();
        let col_widths: Vec<usize> = rows[0].iter().map(|e| e.shape().1).collect();
        let mut total_rows = 0;
        for row in rows {
            if row.len() != ncb {
                return Err(LmiError::Dimension {
                    op: "block (blocks per row)",
                    left: (row.len(), 0),
                    right: (ncb, 0),
                });
            }
            let h = row[0].shape().0;
            for (k, e) in row.iter().enumerate() {
                dims_match("block", e.shape(), (h, col_widths[k]))?;
            }
            total_rows += h;
        }
        let total_cols: usize = col_widths.iter().sum();
        let mut constant = DMatrix::zeros(total_rows, total_cols);
        let mut terms = Vec::new();
        let mut r0 = 0;
        for row in rows {
            let h = row[0].shape().0;
            let mut c0 = 0;
            for e in row {
                let w = e.shape().1;
                constant.view_mut((r0, c0), (h, w)).copy_from(&e.constant);
                terms.extend(e.terms.iter().map(|t| Term {
                    row: t.row + r0,
                    col: t.col + c0,
                    ..*t
                }));
                c0 += w;
            }
            r0 += h;
        }
        Ok(Self { constant, terms })
    }

    /// Value of the expression at the point `x`.
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.constant.clone();
        for t in &self.terms {
            m[(t.row, t.col)] += t.coef * x[t.var];
        }
        m
    }

    /// $\operatorname{tr} E$ as a $1\times1$ expression (square $E$).
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for a non-square expression.
    pub fn trace(&self) -> Result<AffExpr, LmiError> {
        let (r, c) = self.shape();
        if r != c {
            return Err(LmiError::Dimension {
                op: "trace",
                left: (r, c),
                right: (c, r),
            });
        }
        let terms = self
            .terms
            .iter()
            .filter(|t| t.row == t.col)
            .map(|t| Term {
                row: 0,
                col: 0,
                ..*t
            })
            .collect();
        Ok(Self {
            constant: DMatrix::from_element(1, 1, self.constant.trace()),
            terms,
        })
    }

    /// $\langle C, E\rangle = \sum_{ij} C_{ij}E_{ij}$ as a $1\times1$ expression.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for a constant of another shape.
    pub fn inner(&self, c: &DMatrix<f64>) -> Result<AffExpr, LmiError> {
        dims_match("inner", self.shape(), c.shape())?;
        let terms = self
            .terms
            .iter()
            .filter(|t| c[(t.row, t.col)] != 0.0)
            .map(|t| Term {
                row: 0,
                col: 0,
                coef: t.coef * c[(t.row, t.col)],
                var: t.var,
            })
            .collect();
        Ok(Self {
            constant: DMatrix::from_element(1, 1, self.constant.dot(c)),
            terms,
        })
    }

    /// The sub-block of `rows`×`cols` starting at `(r0, c0)`.
    ///
    /// # Errors
    /// [`LmiError::Dimension`] for a block outside the expression.
    pub fn sub_block(
        &self,
        r0: usize,
        c0: usize,
        rows: usize,
        cols: usize,
    ) -> Result<AffExpr, LmiError> {
        let (r, c) = self.shape();
        if r0 + rows > r || c0 + cols > c {
            return Err(LmiError::Dimension {
                op: "sub_block",
                left: (r, c),
                right: (r0 + rows, c0 + cols),
            });
        }
        let terms = self
            .terms
            .iter()
            .filter(|t| t.row >= r0 && t.row < r0 + rows && t.col >= c0 && t.col < c0 + cols)
            .map(|t| Term {
                row: t.row - r0,
                col: t.col - c0,
                ..*t
            })
            .collect();
        Ok(Self {
            constant: self.constant.view((r0, c0), (rows, cols)).into_owned(),
            terms,
        })
    }

    pub(crate) fn max_var(&self) -> Option<usize> {
        self.terms.iter().map(|t| t.var).max()
    }
}
