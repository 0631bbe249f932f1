//! Typed identities of the crane's parts: joints (Eq. 1), cables (Eq. 13), spreader and internal
//! pulleys (Tables I–II) and the named points A–K (Fig. 1–2). Every crate names parts by these, never
//! by bare indices, letters or strings.

use crate::geometry::{CranePoints, Vec3};
use std::fmt;
use std::ops::{Index, IndexMut};

/// A joint of Eq. (1): waist θ0, shoulder θ1, elbow θ2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Joint {
    /// θ0, the waist (frame {0} about z of {G}).
    Waist,
    /// θ1, the shoulder (frame {1} in {0}).
    Shoulder,
    /// θ2, the elbow (frame {2} in {1}).
    Elbow,
}

impl Joint {
    /// The three joints in the order of θ = (θ0, θ1, θ2).
    pub const ALL: [Joint; 3] = [Joint::Waist, Joint::Shoulder, Joint::Elbow];

    /// Index i of θ_i.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The joint of index i of θ_i, if any.
    pub const fn from_index(i: usize) -> Option<Joint> {
        match i {
            0 => Some(Joint::Waist),
            1 => Some(Joint::Shoulder),
            2 => Some(Joint::Elbow),
            _ => None,
        }
    }

    /// The joint's name as in the URDF and on the command line: `waist`, `shoulder`, `elbow`.
    pub const fn name(self) -> &'static str {
        match self {
            Joint::Waist => "waist",
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
        }
    }

    /// The joint named `name` (`waist`, `shoulder`, `elbow`).
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|j| j.name() == name)
    }

    /// The URDF link that carries the joint's child frame: kingpost {0}, arm {1}, forearm {2}.
    pub const fn child_link(self) -> &'static str {
        match self {
            Joint::Waist => "kingpost",
            Joint::Shoulder => "arm",
            Joint::Elbow => "forearm",
        }
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// An actuated cable of Eq. (13): A (shoulder, spool at A) or B (elbow, spool at B).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Cable {
    /// Cable A: A → (D) → E.
    A,
    /// Cable B: B → F → (H) → (I) → J.
    B,
}

impl Cable {
    /// Both cables, A then B.
    pub const ALL: [Cable; 2] = [Cable::A, Cable::B];

    /// Index of the cable in per-cable arrays (A = 0, B = 1).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The cable of index 0 (A) or 1 (B).
    pub const fn from_index(i: usize) -> Option<Cable> {
        match i {
            0 => Some(Cable::A),
            1 => Some(Cable::B),
            _ => None,
        }
    }

    /// The cable's letter, `A` or `B`.
    pub const fn letter(self) -> char {
        match self {
            Cable::A => 'A',
            Cable::B => 'B',
        }
    }

    /// The cable of letter `A` or `B`.
    pub fn from_letter(c: char) -> Option<Cable> {
        match c {
            'A' => Some(Cable::A),
            'B' => Some(Cable::B),
            _ => None,
        }
    }

    /// The motor of the cable in ω = (ω0, ω_A, ω_B): index 1 for A, 2 for B.
    pub const fn motor(self) -> usize {
        1 + self as usize
    }
}

impl fmt::Display for Cable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            Cable::A => "A",
            Cable::B => "B",
        })
    }
}

/// A pulley of the cable routes: spreaders D, H, I and the internal pulley F.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Pulley {
    /// Spreader D on the arm (cable A, transition θ1*).
    D,
    /// Internal pulley F on the arm (always carries cable B).
    F,
    /// Spreader H on the forearm (cable B, transition θ2**).
    H,
    /// Spreader I on the forearm (cable B, transition θ2*).
    I,
}

impl Pulley {
    /// The four pulleys in the order D, F, H, I.
    pub const ALL: [Pulley; 4] = [Pulley::D, Pulley::F, Pulley::H, Pulley::I];
    /// The three spreaders whose contact switches the configuration: D, H, I.
    pub const SPREADERS: [Pulley; 3] = [Pulley::D, Pulley::H, Pulley::I];

    /// Index of the pulley in per-pulley arrays (D, F, H, I = 0..4).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The pulley's point letter.
    pub const fn letter(self) -> char {
        match self {
            Pulley::D => 'D',
            Pulley::F => 'F',
            Pulley::H => 'H',
            Pulley::I => 'I',
        }
    }

    /// The pulley of point letter D, F, H or I.
    pub fn from_letter(c: char) -> Option<Pulley> {
        Pulley::ALL.into_iter().find(|p| p.letter() == c)
    }

    /// The point at the pulley's centre.
    pub const fn point(self) -> Point {
        match self {
            Pulley::D => Point::D,
            Pulley::F => Point::F,
            Pulley::H => Point::H,
            Pulley::I => Point::I,
        }
    }

    /// The cable the pulley carries.
    pub const fn cable(self) -> Cable {
        match self {
            Pulley::D => Cable::A,
            _ => Cable::B,
        }
    }

    /// Index of a spreader in per-spreader arrays (D, H, I = 0..3); `None` for F.
    pub const fn spreader_index(self) -> Option<usize> {
        match self {
            Pulley::D => Some(0),
            Pulley::F => None,
            Pulley::H => Some(1),
            Pulley::I => Some(2),
        }
    }
}

impl fmt::Display for Pulley {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut buf = [0u8; 4];
        f.pad(self.letter().encode_utf8(&mut buf))
    }
}

/// A named point of Fig. 1–2, A to K.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Point {
    /// Spool A exit point, in {0}.
    A,
    /// Spool B exit point, in {0}.
    B,
    /// Shoulder joint, in {0}.
    C,
    /// Spreader pulley D, in {1}.
    D,
    /// Cable A attachment E, in {1}.
    E,
    /// Internal pulley F, in {1}.
    F,
    /// Elbow joint G, in {1}.
    G,
    /// Spreader pulley H, in {2}.
    H,
    /// Spreader pulley I, in {2}.
    I,
    /// Cable B attachment J, in {2}.
    J,
    /// End effector K, in {2}.
    K,
}

impl Point {
    /// All eleven points, A to K.
    pub const ALL: [Point; 11] = [
        Point::A,
        Point::B,
        Point::C,
        Point::D,
        Point::E,
        Point::F,
        Point::G,
        Point::H,
        Point::I,
        Point::J,
        Point::K,
    ];

    /// The point's letter.
    pub const fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// The point of letter A–K; `None` for any other character.
    pub fn from_letter(c: char) -> Option<Point> {
        Point::ALL.into_iter().find(|p| p.letter() == c)
    }

    /// The URDF link of the point: `point_X`.
    pub fn link_name(self) -> String {
        format!("point_{}", self.letter())
    }

    /// The joint whose child frame carries the point: waist {0} for A–C, shoulder {1} for D–G,
    /// elbow {2} for H–K.
    pub const fn frame(self) -> Joint {
        match self {
            Point::A | Point::B | Point::C => Joint::Waist,
            Point::D | Point::E | Point::F | Point::G => Joint::Shoulder,
            _ => Joint::Elbow,
        }
    }
}

impl fmt::Display for Point {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut buf = [0u8; 4];
        f.pad(self.letter().encode_utf8(&mut buf))
    }
}

impl Index<Point> for CranePoints {
    type Output = Vec3;
    fn index(&self, p: Point) -> &Vec3 {
        match p {
            Point::A => &self.a,
            Point::B => &self.b,
            Point::C => &self.c,
            Point::D => &self.d,
            Point::E => &self.e,
            Point::F => &self.f,
            Point::G => &self.g,
            Point::H => &self.h,
            Point::I => &self.i,
            Point::J => &self.j,
            Point::K => &self.k,
        }
    }
}

impl IndexMut<Point> for CranePoints {
    fn index_mut(&mut self, p: Point) -> &mut Vec3 {
        match p {
            Point::A => &mut self.a,
            Point::B => &mut self.b,
            Point::C => &mut self.c,
            Point::D => &mut self.d,
            Point::E => &mut self.e,
            Point::F => &mut self.f,
            Point::G => &mut self.g,
            Point::H => &mut self.h,
            Point::I => &mut self.i,
            Point::J => &mut self.j,
            Point::K => &mut self.k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_round_trip() {
        for j in Joint::ALL {
            assert_eq!(Joint::from_index(j.index()), Some(j));
            assert_eq!(Joint::from_name(j.name()), Some(j));
        }
        for c in Cable::ALL {
            assert_eq!(Cable::from_index(c.index()), Some(c));
            assert_eq!(Cable::from_letter(c.letter()), Some(c));
        }
        for p in Pulley::ALL {
            assert_eq!(Pulley::from_letter(p.letter()), Some(p));
            assert_eq!(p.point().letter(), p.letter());
        }
        for p in Point::ALL {
            assert_eq!(Point::from_letter(p.letter()), Some(p));
        }
        assert_eq!(Point::from_letter('Z'), None);
        assert_eq!(Point::K.letter(), 'K');
        // Display pads like the letters and names it replaces (tables align on it).
        assert_eq!(
            format!("{:<3}|{:>3}|{:<9}|", Cable::B, Pulley::H, Joint::Elbow),
            "B  |  H|elbow    |"
        );
    }

    #[test]
    fn points_index_their_fields() {
        let mut pts = CranePoints {
            a: Vec3::zeros(),
            b: Vec3::zeros(),
            c: Vec3::zeros(),
            d: Vec3::zeros(),
            e: Vec3::zeros(),
            f: Vec3::zeros(),
            g: Vec3::zeros(),
            h: Vec3::zeros(),
            i: Vec3::zeros(),
            j: Vec3::zeros(),
            k: Vec3::zeros(),
        };
        for (n, p) in Point::ALL.into_iter().enumerate() {
            pts[p] = Vec3::new(n as f64, 0.0, 0.0);
        }
        assert_eq!(pts.a.x, 0.0);
        assert_eq!(pts.e.x, 4.0);
        assert_eq!(pts.k.x, 10.0);
        assert_eq!(pts[Point::H], pts.h);
    }
}
