// Number and unit formatting shared by the plots, the summary and the exports.

const SUP = { '-': '⁻', 0: '⁰', 1: '¹', 2: '²', 3: '³', 4: '⁴', 5: '⁵', 6: '⁶', 7: '⁷', 8: '⁸', 9: '⁹' };

// 4 significant digits; exponent form (1.099e5) outside [1e-3, 1e4).
export function fmt(v, digits = 4) {
  if (v == null || Number.isNaN(v)) return '—';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-3) {
    const [m, e] = v.toExponential(digits - 1).split('e');
    return `${m}e${Number(e)}`;
  }
  return Number(v.toPrecision(digits)).toString();
}

// Axis ticks: short, e.g. 2e7, 1.5e5, 0.25.
export function tick(v) {
  if (v == null) return '';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-2) {
    const [m, e] = v.toExponential(2).split('e');
    return `${Number(m)}e${Number(e)}`;
  }
  return Number(v.toPrecision(3)).toString();
}

// "J/s^4" -> "J/s⁴"
export function prettyUnit(u) {
  return String(u ?? '').replace(/\^(-?\d+)/g, (_, d) => [...d].map((c) => SUP[c]).join(''));
}

export function orderLabel(p) {
  return `E⁽${[...String(p)].map((c) => SUP[c]).join('')}⁾`;
}

export const ORDER_NAMES = { 0: 'kinetic', 1: 'Gibbs–Appell', 2: 'jerk', 3: 'snap', 4: 'crackle', 5: 'pop', 6: 'order 6' };

export function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

// "N·m or N" (revolute or prismatic) -> the part that applies to these joints.
export function unitFor(unit, types) {
  const parts = String(unit ?? '').split(' or ');
  if (parts.length !== 2 || !types?.length) return unit;
  if (types.every((t) => t !== 'prismatic')) return parts[0];
  if (types.every((t) => t === 'prismatic')) return parts[1];
  return unit;
}

// The cell that names a joint in a per-joint table (or row): its name, shortened by CSS, whole in the title.
export function jointNameCell(name, tag = 'td', title = name) {
  const cell = document.createElement(tag);
  cell.className = 'jname';
  cell.textContent = name;
  cell.title = title;
  return cell;
}
